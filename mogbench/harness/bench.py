"""``mogbench bench harness``: the harness's own time per attempt, outside
planning and physics.

One real episode is run and every value the backend and the planner return
is recorded. The same episode is then replayed through the decluttering
loop with a backend and a planner that hand those values back at no cost, so
the loop's wall time is the harness's own work: bookkeeping, the per-attempt
record (observed state, every candidate), and turning the record into the
episode file (JSON encoding and the atomic write), divided by planner calls.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--method", default="sog", help="method to drive (default sog: no model needed)")
    p.add_argument("--scene", help="scene file (default: benchmark scene 0)")
    p.add_argument("--backend", default="mujoco")
    p.add_argument("--max-attempts", type=int, default=30, help="attempt cap of the recorded episode")
    p.add_argument("--replays", type=int, default=20, help="times the recorded episode is replayed")


class _Recorder:
    """Forwards calls to ``inner`` and keeps what each method returned, in order."""

    def __init__(self, inner: object) -> None:
        self._inner = inner
        self.log: dict[str, list] = {}

    def __getattr__(self, name: str):
        attr = getattr(self._inner, name)
        if not callable(attr):
            return attr

        def recorded(*args, **kwargs):
            out = attr(*args, **kwargs)
            self.log.setdefault(name, []).append(out)
            return out

        return recorded


class _Replay:
    """Returns the recorded values of each method again, in the same order."""

    name = "replay"

    def __init__(self, log: dict[str, list]) -> None:
        self._log = log
        self._next = dict.fromkeys(log, 0)

    def __getattr__(self, name: str):
        values = self._log.get(name)

        def replay(*args, **kwargs):
            if not values:
                return None
            k = self._next[name]
            self._next[name] = k + 1
            return values[min(k, len(values) - 1)]

        return replay


def run_bench(args: argparse.Namespace) -> dict:
    from mogbench.backends.base import Uncertainty
    from mogbench.harness.backends import make_backend
    from mogbench.harness.declutter import Limits, declutter
    from mogbench.harness.results import encode_episode
    from mogbench.harness.seeding import episode_rngs
    from mogbench.io import write_bytes_atomic
    from mogbench.methods.registry import get_method
    from mogbench.paths import benchmark_scene_path
    from mogbench.scene.format import load_scene

    method = get_method(args.method)
    scene = load_scene(args.scene or benchmark_scene_path(0))
    limits = Limits(max_attempts=args.max_attempts)
    rngs = episode_rngs(args.method, 0)
    backend = _Recorder(make_backend(args.backend, method.object_set, Uncertainty(), False))
    planner = _Recorder(method.make_planner())
    t0 = time.perf_counter()
    record = declutter(backend, planner, scene, limits, rngs.world, rngs.planner)  # type: ignore[arg-type]
    recorded_s = time.perf_counter() - t0
    backend.close()
    n = max(len(record.attempts), 1)

    loop_s = encode_s = 0.0
    with tempfile.TemporaryDirectory() as d:
        for _ in range(args.replays):
            t0 = time.perf_counter()
            again = declutter(_Replay(backend.log), _Replay(planner.log), scene, limits,  # type: ignore[arg-type]
                              rngs.world, rngs.planner)
            t1 = time.perf_counter()
            write_bytes_atomic(Path(d) / "episode.json", encode_episode({"record": again.to_json()}))
            t2 = time.perf_counter()
            loop_s += t1 - t0
            encode_s += t2 - t1
    loop_ms = 1e3 * loop_s / (args.replays * n)
    encode_ms = 1e3 * encode_s / (args.replays * n)
    return {
        "method": args.method,
        "attempts": len(record.attempts),
        "harness_overhead_ms_per_attempt": round(loop_ms + encode_ms, 3),
        "loop_and_record_ms_per_attempt": round(loop_ms, 3),
        "episode_file_ms_per_attempt": round(encode_ms, 3),
        "episode_wall_ms_per_attempt": round(1e3 * recorded_s / n, 1),
    }
