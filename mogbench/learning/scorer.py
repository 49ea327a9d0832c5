"""MOG-Net as a planning scorer: N_g^k for every candidate of one plan in one
batched forward pass (Alg. 2, line 4)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mogbench.errors import ModelError
from mogbench.learning.features import grasp_features
from mogbench.learning.model import MogNet
from mogbench.learning.modelfile import MODEL_JSON, load_model
from mogbench.paths import MODELS_DIR
from mogbench.state import State

# Shipped model name -> the collection policy that produced its dataset.
SHIPPED = {"mognet": "filtered", "randnet": "random", "mognet-plus": "filtered", "mognet-paper": "filtered"}
# Shipped model name -> the reading of the necessary conditions that filtered its data, where not the default.
CONDITIONS = {"mognet-paper": "paper"}


class MogNetScorer:
    """``mogbench.planning.scorers.Scorer`` backed by a MOG-Net model."""

    max_score_per_object = 1.0
    """The predicted N_g never exceeds the group's size (``mu_mog.score_candidates``)."""

    def __init__(self, model: MogNet, name: str = "mognet") -> None:
        self.model = model
        self.name = name

    def score(self, state: State, group: tuple[int, ...], cands: np.ndarray) -> np.ndarray:
        """(K,) predicted number of the group's objects each candidate picks."""
        cands = np.asarray(cands, dtype=float).reshape(-1, 3)
        if len(cands) == 0:
            return np.zeros(0)
        x = grasp_features([state.by_id(i).vertices for i in group], cands, self.model.spec)
        return self.model.predict(x, len(group)).astype(float)


def how_to_produce(name: str) -> str:
    policy = SHIPPED.get(name, "filtered")
    reading = f" --conditions {CONDITIONS[name]}" if name in CONDITIONS else ""
    return (f"python -m mogbench collect --policy {policy}{reading} --samples 1545 -o data/{name} && "
            f"python -m mogbench train --data data/{name} -o mogbench/models/{name}")


def resolve_model_dir(name_or_path: str) -> Path:
    p = Path(name_or_path)
    if name_or_path in SHIPPED or (p.parent == Path(".") and not p.exists()):
        return MODELS_DIR / name_or_path
    return p


def load_mognet(name_or_path: str) -> MogNetScorer:
    """Load a shipped model by name ("mognet", "randnet") or a model directory."""
    directory = resolve_model_dir(name_or_path)
    if not (directory / MODEL_JSON).is_file():
        name = directory.name
        raise ModelError(f"{directory / MODEL_JSON}: MOG-Net model {name_or_path!r} not found; produce it with: "
                         f"{how_to_produce(name)}")
    from mogbench.learning.plus_file import PLUS_SCHEMA, load_plus
    from mogbench.learning.plus_scorer import PlusScorer
    from mogbench.loading import load_document

    doc = load_document(directory / MODEL_JSON, "model", fmt="json")
    if isinstance(doc, dict) and doc.get("schema") == PLUS_SCHEMA:
        return PlusScorer(load_plus(directory), name=directory.name)  # type: ignore[return-value]
    return MogNetScorer(load_model(directory), name=directory.name)
