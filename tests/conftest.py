import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from mogbench.state import ObjectState, State  # noqa: E402


def square(cx: float, cy: float, side: float, angle: float = 0.0) -> np.ndarray:
    h = side / 2
    v = np.array([[-h, -h], [h, -h], [h, h], [-h, h]])
    c, s = np.cos(angle), np.sin(angle)
    return v @ np.array([[c, s], [-s, c]]) + [cx, cy]


def make_state(*polys: np.ndarray) -> State:
    return State(tuple(ObjectState(i, p) for i, p in enumerate(polys)))


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(1234)
