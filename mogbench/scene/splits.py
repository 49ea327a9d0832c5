"""Scene splits: which scene files an experiment runs on.

- ``benchmark``: the 10 benchmark scenes, seeds 0-9, ``scenes/seed_NNN.json``
  (the paper's 10 decluttering scenes; the CI regression uses these).
- ``test``: a held-out split of 20 scenes, seeds 100-119, from the same
  generator (``python -m mogbench scene --seed N -o scenes/test/seed_N.json``),
  listed by the index ``scenes/test/split.json``.
- ``confirm``: a confirmation split of 20 scenes, seeds 200-219, the same way
  (``scenes/confirm/``). It is for the one comparison a choice made with the
  test split still needs: a model or setting picked because it did best on the
  test scenes is flattered there, as one picked on the benchmark scenes is on
  those (docs/fidelity.md, section 5). Run it once per such question, decided
  before it is run, and report what it says.

Data collection draws its scenes from seed 1000 up (``learning.collect``)
and refuses the seeds of every split, so no two ever share a scene.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

from mogbench.errors import SceneError
from mogbench.paths import SCENES_DIR, benchmark_scene_path

SPLIT_SCHEMA = "mogbench.split/1"
BENCHMARK_SEEDS = tuple(range(10))
TEST_SEEDS = tuple(range(100, 120))
"""Held-out scenes: disjoint from the benchmark (0-9) and from collection (>= 1000)."""
CONFIRM_SEEDS = tuple(range(200, 220))
"""Confirmation scenes: disjoint from every other split and from collection."""
HELD_OUT_SEEDS = {"test": TEST_SEEDS, "confirm": CONFIRM_SEEDS}
"""The splits read from an index file ``scenes/<name>/split.json``, by name."""
SPLIT_SEEDS = {"benchmark": BENCHMARK_SEEDS, **HELD_OUT_SEEDS}
"""Every split's seeds, by name."""
SPLITS = tuple(SPLIT_SEEDS)


def split_index(split: str) -> Path:
    """The index file of a held-out split."""
    return SCENES_DIR / split / "split.json"


def reserved_seed(seed: int) -> str | None:
    """The split a scene seed belongs to, or None (free for data collection)."""
    return next((name for name, seeds in SPLIT_SEEDS.items() if seed in seeds), None)


def describe_seeds() -> str:
    """Every split's seed range, for error messages: 'benchmark 0-9, test 100-119, ...'."""
    return ", ".join(f"{name} {seeds[0]}-{seeds[-1]}" for name, seeds in SPLIT_SEEDS.items())


@dataclass(frozen=True)
class SplitScene:
    seed: int
    path: Path


def split_scenes(split: str, index: Path | None = None) -> tuple[SplitScene, ...]:
    """The scenes of a split, in seed order. A held-out split is read from its
    index file (``index``, default ``split_index(split)``); a missing or
    corrupt index, a listed file that is missing or does not match its recorded
    checksum, or a seed outside the split's range, is a SceneError naming the
    file."""
    if split == "benchmark":
        return tuple(SplitScene(s, benchmark_scene_path(s)) for s in BENCHMARK_SEEDS)
    if split not in HELD_OUT_SEEDS:
        raise SceneError(f"unknown scene split {split!r}; choose one of {', '.join(SPLITS)}")
    index = Path(index) if index is not None else split_index(split)
    try:
        doc = json.loads(index.read_text())
    except OSError as e:
        raise SceneError(f"{index}: cannot read the scene split index ({e.strerror or e})") from None
    except ValueError as e:
        raise SceneError(f"{index}: scene split index is not valid JSON ({e})") from None
    if not isinstance(doc, dict) or doc.get("schema") != SPLIT_SCHEMA or not isinstance(doc.get("scenes"), list):
        raise SceneError(f"{index}: not a {SPLIT_SCHEMA} scene split index (needs schema and a scenes list)")
    out = []
    for k, item in enumerate(doc["scenes"]):
        try:
            seed, name, sha = int(item["seed"]), str(item["file"]), str(item["sha256"])
        except (KeyError, TypeError, ValueError):
            raise SceneError(f"{index}: scenes[{k}] needs seed, file and sha256") from None
        if seed not in HELD_OUT_SEEDS[split]:  # a scene of another split, or of the training data, in this one
            raise SceneError(f"{index}: scenes[{k}] has seed {seed}, outside split {split!r} "
                             f"({describe_seeds()})")
        path = index.parent / name
        try:
            data = path.read_bytes()
        except OSError as e:
            raise SceneError(f"{path}: scene of split {doc.get('name', split)!r} cannot be read "
                             f"({e.strerror or e}); listed in {index}") from None
        if hashlib.sha256(data).hexdigest() != sha:
            raise SceneError(f"{path}: does not match the checksum recorded in {index} (corrupt or edited); "
                             f"regenerate it with: python -m mogbench scene --seed {seed} -o {path}")
        out.append(SplitScene(seed, path))
    if not out:
        raise SceneError(f"{index}: the split lists no scene")
    return tuple(out)


def write_index(directory: Path, seeds: tuple[int, ...], name: str) -> dict:
    """The index of ``directory``'s scene files ``seed_NNN.json`` (checksums of their bytes)."""
    from mogbench.io import write_json_atomic

    scenes = []
    for s in seeds:
        f = directory / f"seed_{s:03d}.json"
        scenes.append({"seed": s, "file": f.name, "sha256": hashlib.sha256(f.read_bytes()).hexdigest()})
    doc = {"schema": SPLIT_SCHEMA, "name": name,
           "command": f"python -m mogbench scene --seed N -o scenes/{name}/seed_N.json (N = {seeds[0]}..{seeds[-1]})",
           "scenes": scenes}
    write_json_atomic(directory / "split.json", doc)
    return doc
