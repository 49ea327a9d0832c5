"""Watching the pick cycle without touching it.

A ``PickWatcher`` is told when each phase of ``pick.Cell.run`` begins and
ends, and is sampled on its own clock of simulated time while the phase
runs: a replay's trajectory (``Periodic``, at 15 Hz), the validation suite's
probes (every step of the squeeze, every 50 ms of the carry) and ``mogbench
explain``. Watchers only read ``mjData``: a run with watchers is the same run,
bit for bit, as one without (``tests/test_watcher.py`` checks it).
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco


class PickWatcher:
    """Reads the cell while it runs; every hook does nothing unless overridden."""

    def period_s(self, phase: str) -> float | None:
        """How often ``sample`` is called during ``phase``, in simulated
        seconds: None, not at all; 0, after every step. The clock carries over
        from phase to phase: a watcher sampled at 15 Hz throughout sees 15 Hz
        across the phases' boundaries."""
        return None

    def begin(self, phase: str, data: mujoco.MjData) -> None:
        """The phase is about to take its first step."""

    def sample(self, phase: str, data: mujoco.MjData) -> None:
        """A step of ``phase`` has just been taken and this watcher is due."""

    def end(self, phase: str, data: mujoco.MjData, completed: bool) -> None:
        """The phase took its last step; ``completed`` is False when it was
        cut short by an abort (a blocked descent, a blow-up)."""


class Periodic(PickWatcher):
    """``callback(data)`` every ``period_s`` of simulated time, in every phase."""

    def __init__(self, callback: Callable[[mujoco.MjData], None], period_s: float) -> None:
        if not period_s >= 0:
            raise ValueError(f"a sampling period must be >= 0 s, got {period_s!r}")
        self.callback = callback
        self.every_s = float(period_s)

    def period_s(self, phase: str) -> float:
        return self.every_s

    def sample(self, phase: str, data: mujoco.MjData) -> None:
        self.callback(data)
