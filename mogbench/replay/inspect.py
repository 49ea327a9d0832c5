"""Read a replay back with Rerun's own chunk API (``rerun.chunk.RrdReader``):
which entities it holds, the range of each timeline, and the values of a
scalar series. Used by ``mogbench replay`` to check a file before opening it,
and by the tests."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mogbench.errors import ResultsError


@dataclass(frozen=True)
class ReplaySummary:
    path: Path
    size_bytes: int
    application_id: str
    recording_id: str
    entities: frozenset[str]
    """Entity paths with data, each with a leading slash (``/world/cell/table``)."""
    time_ranges: dict[str, tuple[float, float]]
    """Timeline -> (min, max): seconds for durations, counts for sequences."""
    n_chunks: int

    def describe(self) -> str:
        lines = [f"{self.path}: {self.size_bytes / 1e6:.1f} MB, recording {self.recording_id!r}, "
                 f"{len(self.entities)} entities, {self.n_chunks} chunks"]
        for name, (lo, hi) in sorted(self.time_ranges.items()):
            lines.append(f"  timeline {name}: {lo:g} .. {hi:g}")
        return "\n".join(lines)


def _open(path: Path):
    from rerun.chunk import RrdReader

    if not path.is_file():
        raise ResultsError(f"{path}: no such replay file")
    try:
        reader = RrdReader(path)
        recordings = reader.recordings()
    except Exception as e:  # the reader raises its own error types for a non-RRD file
        raise ResultsError(f"{path}: not a readable Rerun recording ({e})") from None
    if not recordings:
        raise ResultsError(f"{path}: holds no Rerun recording")
    return reader, recordings[0]


def _seconds(column) -> np.ndarray:
    import pyarrow as pa

    t = column.type
    values = column.cast(pa.int64()).to_numpy(zero_copy_only=False) if pa.types.is_duration(t) else \
        column.to_numpy(zero_copy_only=False)
    if pa.types.is_duration(t):
        scale = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}[t.unit]
        return values.astype(float) * scale
    return values.astype(float)


def read_replay(path: str | Path) -> ReplaySummary:
    """Summarise a ``.rrd`` file; a missing or unreadable one raises ``ResultsError``."""
    path = Path(path)
    reader, store = _open(path)
    entities: set[str] = set()
    ranges: dict[str, tuple[float, float]] = {}
    n = 0
    try:
        chunks = reader.stream(store=store).to_chunks()
    except Exception as e:
        raise ResultsError(f"{path}: truncated or corrupted Rerun recording ({e})") from None
    for chunk in chunks:
        n += 1
        if chunk.is_empty or chunk.entity_path.startswith("/__"):
            continue
        entities.add(chunk.entity_path)
        batch = chunk.to_record_batch()
        for name in chunk.timeline_names:
            v = _seconds(batch.column(name))
            if len(v):
                lo, hi = ranges.get(name, (np.inf, -np.inf))
                ranges[name] = (min(lo, float(v.min())), max(hi, float(v.max())))
    return ReplaySummary(path, path.stat().st_size, store.application_id, store.recording_id,
                         frozenset(entities), ranges, n)


def scalar_series(path: str | Path, entity: str, timeline: str = "robot_time") -> tuple[np.ndarray, np.ndarray]:
    """(times, values) of a ``Scalars`` entity, sorted by time."""
    path = Path(path)
    reader, store = _open(path)
    entity = entity if entity.startswith("/") else f"/{entity}"
    ts, vs = [], []
    for chunk in reader.stream(store=store).to_chunks():
        if chunk.entity_path != entity or timeline not in chunk.timeline_names:
            continue
        batch = chunk.to_record_batch()
        col = [c for c in batch.schema.names if c.endswith(":scalars")]
        if not col:
            continue
        ts.append(_seconds(batch.column(timeline)))
        vs.append(np.array([float(np.asarray(x)[0]) for x in batch.column(col[0]).to_pylist()]))
    if not ts:
        return np.zeros(0), np.zeros(0)
    t, v = np.concatenate(ts), np.concatenate(vs)
    order = np.argsort(t, kind="stable")
    return t[order], v[order]
