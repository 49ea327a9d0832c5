"""The runs a report compares: each results directory given on the command
line (a single method's, or a ``--method all`` run holding one per method),
read with the harness's own loaders (``harness.results``), its summary
(metrics as the harness computed them) and its episode documents."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from mogbench.errors import ResultsError
from mogbench.harness.results import find_summaries, load_episode_doc, load_summary


@dataclass(frozen=True)
class RunData:
    path: Path
    name: str
    """How the report names this run: the method's label, with the directory when labels repeat."""
    summary: dict
    episodes: tuple[dict, ...]


def load_runs(paths: Sequence[str | Path]) -> list[RunData]:
    """Every results directory under ``paths``, in order."""
    dirs: list[Path] = []
    for p in paths:
        dirs.extend(find_summaries(Path(p)))
    if not dirs:
        raise ResultsError("no results directory given")
    summaries = [load_summary(d) for d in dirs]
    labels = [s.get("label", s["method"]) for s in summaries]
    repeated = {k for k, n in Counter(labels).items() if n > 1}
    runs = []
    for d, s, label in zip(dirs, summaries, labels):
        episodes = tuple(load_episode_doc(d / e["file"]) for e in s["episodes"])
        name = f"{label} [{d.name}]" if label in repeated else label
        runs.append(RunData(d, name, s, episodes))
    return runs
