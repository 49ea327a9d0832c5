"""The learned scorers (MOG-Net, Rand-Net) come from ``mogbench.learning``;
a missing model stops the method with a message saying how to produce it."""

from __future__ import annotations

from typing import TYPE_CHECKING

from mogbench.errors import ModelError

if TYPE_CHECKING:
    from mogbench.planning.scorers import Scorer

HOW_TO = (
    "collect a dataset and train a model: python -m mogbench collect --policy {policy} -o data/{name} && "
    "python -m mogbench train --data data/{name} -o mogbench/models/{name}"
)


def load_learned_scorer(name: str) -> Scorer:
    """``load_mognet(name)``; ``name`` is "mognet" or "randnet"."""
    try:
        from mogbench.learning import load_mognet  # type: ignore[attr-defined]
    except ImportError:
        try:
            from mogbench.learning.scorer import load_mognet
        except ImportError:
            policy = "random" if name == "randnet" else "filtered"
            raise ModelError(
                f"method needs the {name!r} model, but mogbench.learning cannot load models in this checkout; "
                + HOW_TO.format(policy=policy, name=name)
            ) from None
    return load_mognet(name)
