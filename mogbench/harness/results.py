"""The results directory of one method's run::

    run.json              what was run (schema, version, options): checked on resume
    episodes/<scene>.json one episode document each (harness.episode)
    summary.json          per-episode metrics and mean +- 95% CI over episodes
    episodes.csv          one row per episode
    table.csv, table.md   the Table II row beside the paper's

Every file is written atomically, so a killed run leaves only whole files
(and perhaps a hidden ``.*.tmp``, removed when the run resumes). A run
resumed into the same directory keeps finished episodes.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Mapping
from pathlib import Path

import orjson

from mogbench.errors import ResultsError
from mogbench.harness.episode import EPISODE_SCHEMA, EpisodeSpec
from mogbench.harness.metrics import METRICS, EpisodeMetrics, summarize
from mogbench.io import write_bytes_atomic, write_json_atomic, write_text_atomic
from mogbench.loading import load_object
from mogbench.methods.base import MethodSpec

RESULTS_SCHEMA = "mogbench.results/1"
SUMMARY_SCHEMA = "mogbench.summary/1"
MANIFEST = "run.json"
SUMMARY = "summary.json"


def _read_json(path: Path, kind: str = "results") -> dict:
    return load_object(path, kind, fmt="json")


def check_episode_doc(doc: dict, path: Path) -> dict:
    """The parts of a stored episode that summaries and reports read, with
    their types: a damaged file is named here, not in a traceback later."""
    record, metrics = doc.get("record"), doc.get("metrics")
    if not isinstance(doc.get("spec"), dict) or not isinstance(record, dict) or not isinstance(metrics, dict):
        raise ResultsError(f"{path}: episode file without its spec, record and metrics; delete it to run it again")
    for m in METRICS:
        v = metrics.get(m)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or math.isinf(v):
            raise ResultsError(f"{path}: metric {m!r} must be a number, got {v!r}; delete the file to run it again")
    if not isinstance(record.get("attempts"), list) or not isinstance(record.get("in_box"), list) or \
            not isinstance(record.get("termination"), str) or isinstance(record.get("n_objects"), bool) or \
            not isinstance(record.get("n_objects"), int):
        raise ResultsError(f"{path}: episode record without attempts, in_box, termination or n_objects")
    if not isinstance(doc.get("wall_time_s", 0.0), (int, float)):
        raise ResultsError(f"{path}: wall_time_s must be a number")
    return doc


def load_episode_doc(path: str | Path) -> dict:
    """One episode document (``harness.episode.run_episode``), schema-checked."""
    doc = load_object(path, "episode", fmt="json")
    if doc.get("schema") != EPISODE_SCHEMA:
        raise ResultsError(f"{path}: not a mogbench episode (schema {doc.get('schema')!r}, expected {EPISODE_SCHEMA!r})")
    return check_episode_doc(doc, Path(path))


def run_options(spec: EpisodeSpec, protocol: dict | None = None) -> dict:
    """The options shared by every episode of a run (all but the scene and,
    under a protocol, the episode's task, replaced by the protocol's options)."""
    ident = spec.identity()
    for k in ("scene_name", "seed", "scene_sha256", "task"):
        ident.pop(k, None)
    if protocol is not None and protocol.get("protocol") != "declutter":
        ident["protocol"] = protocol
    return ident


class ResultsDir:
    def __init__(self, path: Path, method: MethodSpec, options: dict) -> None:
        from mogbench import __version__

        self.path = Path(path)
        self.method = method
        self.options = options
        manifest = self.path / MANIFEST
        if manifest.exists():
            old = _read_json(manifest)
            if old.get("schema") != RESULTS_SCHEMA:
                raise ResultsError(
                    f"{self.path}: written by an incompatible mogbench (results schema {old.get('schema')!r}, "
                    f"this version writes {RESULTS_SCHEMA!r}); choose another --out"
                )
            if old.get("method") != method.name or old.get("options") != options:
                diff = _differences(old.get("options") or {}, options)
                if old.get("method") != method.name:
                    diff.insert(0, f"method {old.get('method')!r} vs {method.name!r}")
                raise ResultsError(f"{self.path}: holds a run with different options ({'; '.join(diff)}); "
                                   "choose another --out to keep both")
        else:
            self.path.mkdir(parents=True, exist_ok=True)
            write_json_atomic(manifest, {"schema": RESULTS_SCHEMA, "mogbench_version": __version__,
                                         "method": method.name, "options": options})
        for stale in self.path.rglob(".*.tmp"):
            stale.unlink(missing_ok=True)

    @property
    def label(self) -> str:
        """The method's label, plus the model, the reading of the conditions
        and the materials file when the run replaced the method's own or the
        cell's (``run --model``, ``--conditions``, ``--materials``), so that
        tables never show such a run under the plain method's name."""
        extra = [f"{k} {self.options[k]}" for k in ("model", "conditions") if self.options.get(k)]
        materials = (self.options.get("backend_options") or {}).get("materials")
        if materials:  # a cell other than the default one (run --materials)
            extra.append(f"materials {materials}")
        return f"{self.method.label} [{', '.join(extra)}]" if extra else self.method.label

    def episode_path(self, spec: EpisodeSpec) -> Path:
        return self.path / "episodes" / f"{spec.file_stem}.json"

    def load_episode(self, spec: EpisodeSpec) -> dict | None:
        """The finished episode of ``spec``, or None if it has not run yet."""
        path = self.episode_path(spec)
        if not path.exists():
            return None
        doc = _read_json(path, "episode")
        if doc.get("schema") != EPISODE_SCHEMA:
            raise ResultsError(f"{path}: written by an incompatible mogbench (episode schema {doc.get('schema')!r}, "
                               f"expected {EPISODE_SCHEMA!r})")
        check_episode_doc(doc, path)
        stored = dict(doc["spec"])
        stored.pop("scene_source", None)
        if stored != spec.identity():
            raise ResultsError(f"{path}: was run with a different specification "
                               f"({'; '.join(_differences(stored, spec.identity()))}); choose another --out")
        return doc

    def save_episode(self, doc: dict) -> Path:
        from mogbench.harness.protocols import Task

        stem = Task.from_json(doc["spec"].get("task")).file_stem(doc["spec"]["scene_name"])
        path = self.path / "episodes" / f"{stem}.json"
        write_bytes_atomic(path, encode_episode(doc))
        return path

    def write_summary(self, docs: Iterable[dict]) -> dict:
        from mogbench import __version__
        from mogbench.harness.records import record_digest
        from mogbench.harness.table import paper_metrics, table_markdown

        docs = sorted(docs, key=lambda d: (d["spec"]["seed"], d["spec"]["scene_name"]))
        episodes = [
            {"scene": d["spec"]["scene_name"], "seed": d["spec"]["seed"],
             "file": f"episodes/{d['spec']['scene_name']}.json",
             "termination": d["record"]["termination"], "n_objects": d["record"]["n_objects"], **d["metrics"],
             "record_digest": record_digest(d["record"])}
            for d in docs
        ]
        estimates = summarize([EpisodeMetrics(**{m: d["metrics"][m] for m in METRICS}) for d in docs])
        summary = {
            "schema": SUMMARY_SCHEMA,
            "mogbench_version": __version__,
            "method": self.method.name,
            "label": self.label,
            "object_set": self.options["object_set"],
            "options": self.options,
            "n_episodes": len(episodes),
            # the floating-point kernels the episodes ran on (numerics.py); older episode files: unrecorded
            "numerics": sorted({str(d.get("numerics", "unrecorded")) for d in docs}),
            "episodes": episodes,
            "metrics": {m: estimates[m].to_json() for m in METRICS},
            "paper": None if self.method.paper_row is None else paper_metrics(self.method.paper_row),
        }
        write_json_atomic(self.path / SUMMARY, summary)
        write_text_atomic(self.path / "episodes.csv", _csv(
            ["method", "scene", "seed", "termination", "n_objects", *METRICS],
            [[self.method.name, e["scene"], e["seed"], e["termination"], e["n_objects"], *(e[m] for m in METRICS)]
             for e in episodes]))
        rows = [[f"{self.label} (mogbench)", *_flat(summary["metrics"])]]
        if summary["paper"] is not None:
            rows.append([f"{self.method.label} (paper)", *_flat(summary["paper"])])
        write_text_atomic(self.path / "table.csv", _csv(
            ["method", *[f"{m}_{s}" for m in METRICS for s in ("mean", "ci95")]], rows))
        write_text_atomic(self.path / "table.md", table_markdown([summary], with_paper=True) + "\n")
        return summary


    def write_protocol_summary(self, docs: Iterable[dict], protocol) -> dict:
        """summary.json, rounds.csv, table.csv and table.md of an opo/apt/pta run (``harness.protocol_results``)."""
        from mogbench import __version__
        from mogbench.harness.protocol_results import protocol_csv_rows, protocol_summary, protocol_table, round_rows
        from mogbench.harness.protocols import Task
        from mogbench.harness.records import record_digest

        docs = list(docs)
        part = protocol_summary(docs, protocol)
        episodes = [
            {"scene": d["spec"]["scene_name"], "seed": d["spec"]["seed"], "task": d["spec"].get("task"),
             "file": f"episodes/{Task.from_json(d['spec'].get('task')).file_stem(d['spec']['scene_name'])}.json",
             "termination": d["record"]["termination"], "n_objects": d["record"]["n_objects"], **d["metrics"],
             "record_digest": record_digest(d["record"])}
            for d in docs
        ]
        summary = {
            "schema": SUMMARY_SCHEMA, "mogbench_version": __version__, "method": self.method.name,
            "label": self.label, "object_set": self.options["object_set"], "options": self.options,
            "n_episodes": len(episodes), "episodes": episodes, **part, "paper": None,
        }
        write_json_atomic(self.path / SUMMARY, summary)
        write_text_atomic(self.path / "rounds.csv", _csv(*round_rows(summary)))
        write_text_atomic(self.path / "table.csv", _csv(*protocol_csv_rows(summary)))
        write_text_atomic(self.path / "table.md", protocol_table([summary]) + "\n")
        return summary


def encode_episode(doc: dict) -> bytes:
    """Episode files hold every candidate of every attempt (hundreds of kB to
    a few MB): compact JSON by orjson, which formats floats about ten times
    faster than the standard library and is what keeps the harness's own
    time per attempt under 5 ms for the planners that try many groups."""
    return orjson.dumps(doc, option=orjson.OPT_APPEND_NEWLINE)


def _flat(metrics: Mapping) -> list:
    return [v for m in METRICS for v in (metrics[m]["mean"], metrics[m]["ci95"])]


def _csv(header: list[str], rows: list[list]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()


def _differences(old: Mapping, new: Mapping) -> list[str]:
    keys = sorted(set(old) | set(new))
    out = [f"{k}: {old.get(k)!r} vs {new.get(k)!r}" for k in keys if old.get(k) != new.get(k)] or ["?"]
    if old.get("cell") != new.get("cell"):
        out.append("the simulated cell's contact materials differ (another --materials file, or results written "
                   "before the default cell changed on 2026-12-15: docs/mujoco.md)")
    return out


DRY_RUN_LOG = "dry-run.log"


def refuse_dry_run(path: Path) -> None:
    """A dry run (``run --backend real`` without ``--live``) moved nothing: it is not a result."""
    manifest = (path if path.is_dir() else path.parent) / MANIFEST
    if manifest.exists() and _read_json(manifest).get("dry_run"):
        raise ResultsError(f"{manifest.parent}: a dry run of the real cell (nothing moved), not a measured run; "
                           f"its waypoints are in {manifest.parent / DRY_RUN_LOG}")


def write_dry_run_manifest(path: Path, options: dict) -> None:
    from mogbench import __version__

    write_json_atomic(Path(path) / MANIFEST, {"schema": RESULTS_SCHEMA, "mogbench_version": __version__,
                                              "dry_run": True, "options": options})


def load_summary(path: Path) -> dict:
    """A results directory's summary, checked for a compatible schema."""
    path = Path(path)
    refuse_dry_run(path)
    f = path / SUMMARY if path.is_dir() else path
    if not f.exists():
        raise ResultsError(f"{path}: no {SUMMARY} (not a mogbench results directory, or the run has not finished)")
    data = _read_json(f)
    if data.get("schema") != SUMMARY_SCHEMA:
        raise ResultsError(f"{f}: written by an incompatible mogbench (summary schema {data.get('schema')!r}, "
                           f"expected {SUMMARY_SCHEMA!r})")
    for key in ("method", "episodes", "metrics"):
        if key not in data:
            raise ResultsError(f"{f}: missing {key!r}")
    return data


def find_summaries(path: Path) -> list[Path]:
    """``path`` itself if it is a results directory, else its results subdirectories (a ``--method all`` run)."""
    path = Path(path)
    if not path.exists():
        raise ResultsError(f"{path}: no such results directory")
    if (path / SUMMARY).exists() or (path / MANIFEST).exists() or not path.is_dir():
        refuse_dry_run(path)
        return [path]
    subs = sorted(p.parent for p in path.glob(f"*/{SUMMARY}"))
    if not subs:
        raise ResultsError(f"{path}: no {SUMMARY} here or in its subdirectories")
    return subs
