"""Rerun replays of decluttering episodes: ``recorder.EpisodeRecorder`` (the harness hook behind
``run --record``), ``inspect.read_replay`` (read a ``.rrd`` back), ``viewer`` (``mogbench replay``)."""
