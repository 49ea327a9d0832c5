"""Test doubles for the harness tests: a small deterministic world that obeys
the Backend protocol and a trivial planner. Not a simulator: grasps succeed
or fail by a simple distance rule plus the episode's random generator, so
the harness's bookkeeping can be checked against known outcomes.

Importable by name (``test_harness_doubles:SPEC``) from worker processes:
the tests put this directory on PYTHONPATH."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass

import numpy as np

from mogbench.backends.base import Observation, Outcome, Uncertainty
from mogbench.grasp import Grasp
from mogbench.methods.base import MethodSpec
from mogbench.methods.paper import TABLE2
from mogbench.scene.format import Scene, SceneObject, save_scene
from mogbench.state import ObjectState, State

ATTEMPT_TIME_S = 12.0
OBSERVE_TIME_S = 0.5
REACH_M = 0.03


class ToyWorld:
    """Objects within REACH_M of the grasp centre go to the box with probability
    p_pick each (at most 4); each object left behind falls off the table with
    probability p_fall."""

    name = "toy"

    def __init__(self, object_set: str, uncertainty: Uncertainty, perception: bool = False,
                 p_pick: float = 0.7, p_fall: float = 0.05) -> None:
        self.object_set = object_set
        self.uncertainty = uncertainty
        self.p_pick = 0.9 if object_set == "frictional" else p_pick
        self.p_fall = p_fall
        self.closed = 0
        self._objects: dict[int, np.ndarray] = {}
        self._t = 0.0

    def reset(self, scene: Scene, random_state: np.random.Generator) -> None:
        self._rng = random_state
        self._objects = {o.id: np.array(o.vertices) for o in scene.objects}
        self._t = 0.0

    def observe(self) -> Observation:
        self._t += OBSERVE_TIME_S
        objs = []
        for oid, v in self._objects.items():
            d = self._rng.normal(0.0, self.uncertainty.sigma_x, 2)
            objs.append(ObjectState(oid, v + d))
        return Observation(State(tuple(objs)), perception_time_s=OBSERVE_TIME_S)

    def execute(self, grasp: Grasp) -> Outcome:
        self._t += ATTEMPT_TIME_S
        g = np.array([grasp.x, grasp.y]) + self._rng.normal(0.0, self.uncertainty.sigma_u_xy, 2)
        near = sorted(oid for oid, v in self._objects.items() if np.linalg.norm(v.mean(0) - g) < REACH_M)
        picked = [oid for oid in near if self._rng.random() < self.p_pick][:4]
        fell = [oid for oid in near if oid not in picked and self._rng.random() < self.p_fall]
        for oid in picked + fell:
            del self._objects[oid]
        return Outcome(in_box=tuple(picked), execution_time_s=ATTEMPT_TIME_S,
                       failure=None if picked else "nothing lifted", left_table=tuple(fell), commanded=grasp)

    def objects_on_table(self) -> int:
        return len(self._objects)

    def robot_time_s(self) -> float:
        return self._t

    def close(self) -> None:
        self.closed += 1


class SlowToyWorld(ToyWorld):
    """The toy world taking real time per attempt (TOY_DELAY_S), to be killed mid-run."""

    def __init__(self, *args, delay_s: float, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.delay_s = delay_s

    def execute(self, grasp: Grasp) -> Outcome:
        time.sleep(self.delay_s)
        return super().execute(grasp)


def make_backend(object_set: str, uncertainty: Uncertainty, perception: bool = False, **options) -> ToyWorld:
    delay = float(os.environ.get("TOY_DELAY_S", "0"))
    if delay > 0:
        return SlowToyWorld(object_set, uncertainty, perception, delay_s=delay, **options)
    return ToyWorld(object_set, uncertainty, perception, **options)


@dataclass(frozen=True)
class ToyPlan:
    grasp: Grasp | None
    group: tuple[int, ...]

    def to_json(self) -> dict:
        return {"grasp": None if self.grasp is None else self.grasp.to_json(), "group": list(self.group),
                "tried": [{"group": list(self.group), "candidates": [], "gamma": [], "score": []}]}


class NearestPlanner:
    """Grasps the lowest-id object at its observed centroid, jittered by random_state."""

    def plan(self, state: State, random_state: np.random.Generator) -> ToyPlan:
        if not len(state):
            return ToyPlan(None, ())
        o = min(state.objects, key=lambda o: o.id)
        c = o.vertices.mean(0) + random_state.normal(0.0, 0.001, 2)
        return ToyPlan(Grasp(float(c[0]), float(c[1]), float(random_state.uniform(-1, 1))), (o.id,))


class MissPlanner:
    """Always grasps empty table: every attempt fails."""

    def plan(self, state: State, random_state: np.random.Generator) -> ToyPlan:
        return ToyPlan(Grasp(10.0, 10.0, 0.0), ())


class NoGraspPlanner:
    def plan(self, state: State, random_state: np.random.Generator) -> ToyPlan:
        return ToyPlan(None, ())


SPEC = MethodSpec("toy", "Toy", "frictional", TABLE2["sog"], lambda u: NearestPlanner())
MISS = MethodSpec("toy-miss", "Toy miss", "frictional", TABLE2["sog"], lambda u: MissPlanner())
NOGRASP = MethodSpec("toy-nograsp", "Toy no grasp", "frictional", TABLE2["sog"], lambda u: NoGraspPlanner())

BACKEND = "test_harness_doubles:make_backend"
METHOD = "test_harness_doubles:SPEC"


def square(cx: float, cy: float, half: float = 0.01) -> np.ndarray:
    return np.array([[cx - half, cy - half], [cx + half, cy - half], [cx + half, cy + half], [cx - half, cy + half]])


def toy_scene(n: int = 6, seed: int | None = 7) -> Scene:
    objs = tuple(SceneObject(i, square(-0.25 + 0.08 * i, 0.05 * (i % 3)), 0.02, 0.01, None, None) for i in range(n))
    return Scene(objs, seed=seed)


def write_toy_scenes(directory, n_scenes: int = 3, n_objects: int = 6) -> list:
    paths = []
    for k in range(n_scenes):
        p = directory / f"toy_{k}.json"
        save_scene(toy_scene(n_objects, seed=100 + k), p)
        paths.append(p)
    return paths
