"""The decluttering task of the cell as a dm_env environment built with
dm_control's composer (docs/environments.md): ``make_environment(**config)``
is a ``composer.Environment`` over a ``DeclutterTask`` whose root entity,
``CellEntity``, is the MuJoCo cell of the scene (the very MJCF the backend
compiles, ``backends.mujoco.world.build_spec``).

Composer's Environment owns a physics and steps it; the cell's pick cycle
runs in the backend (one step = one attempt: approach, close, lift, box,
seconds of simulated time, with the backend's own controllers), which
composer cannot step from outside without a second copy of that cycle. So
the backend's world stays the one that is simulated and the composer
physics mirrors it: after each reset and attempt the task copies the
cell's state into it, and composer then takes its one physics step of a
control step on the mirror, which the copy in ``after_step`` overwrites.
Composer's own pieces do the rest: its ``random_state`` (the environment's
``np.random.RandomState``) draws each episode's seed, its observables give
the observation (the overhead image is its ``MJCFCamera`` over the mirror),
its discount tells termination from truncation.

- Action: ``BoundedArray`` (3,) grasp (x, y, theta), table frame, the
  workspace and theta in [-pi, pi]; NaN for "no grasp found".
- Observation: ``image`` (``image=True``), the padded perceived objects,
  ``true_*`` with ``true_state=True`` (``observation``).
- Reward: objects delivered by the attempt. The last step's discount is 0
  when the table was cleared (terminated), 1 when a cap ended the episode
  (truncated, as dm_env marks a time limit).
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Any

import numpy as np
from dm_control import composer, mjcf
from dm_control.composer.observation import observable
from dm_env import specs

from mogbench.camera import D435_OVERHEAD
from mogbench.errors import ConfigError

from .action import action_bounds
from .config import EnvConfig
from .core import DeclutterCore
from .observation import ID_MAX, TRUE_PREFIX, padded_shapes

SEED_RANGE = 2**31 - 1
"""Episode seeds drawn from the environment's random_state: non-negative, like scene seeds."""


class CellEntity(composer.ModelWrapperEntity):
    """The cell of one scene as a composer entity: the backend's MJCF."""

    def _build(self, core: DeclutterCore) -> None:  # type: ignore[override]
        from mogbench.backends.mujoco.backend import MujocoBackend
        from mogbench.backends.mujoco.world import build_spec

        if not isinstance(core.backend, MujocoBackend):
            raise ConfigError(f"dm_env environment: the composer physics mirrors the MuJoCo cell; backend "
                              f"{core.config.backend!r} is not it (use the Gymnasium environment)")
        spec = build_spec(core.scene, core.backend.material, cell=core.backend.cell_materials)
        super()._build(mjcf.from_xml_string(spec.to_xml()))

    def mirror(self, physics: mjcf.Physics, core: DeclutterCore) -> None:
        """Copy the backend's world into ``physics`` (same model, same layout)."""
        src = core.backend.data  # type: ignore[attr-defined]
        dst = physics.data
        for name in ("qpos", "qvel", "act", "ctrl", "mocap_pos", "mocap_quat"):
            getattr(dst, name)[:] = getattr(src, name)
        dst.time = src.time
        physics.forward()


class _Array(observable.Generic):
    """A generic observable that states its spec, so composer does not infer it."""

    def __init__(self, fn: Any, spec: specs.Array) -> None:
        super().__init__(fn)
        self._spec = spec

    @property
    def array_spec(self) -> specs.Array:
        return self._spec


class DeclutterTask(composer.Task):
    def __init__(self, config: EnvConfig, episode_seed: int | None = None) -> None:
        """``episode_seed``: every episode seeded with it (the harness's episode
        of that seed); None: each draws its seed from composer's random_state."""
        self.core = DeclutterCore(config)
        self.episode_seed = episode_seed
        self._cell = CellEntity(self.core)
        low, high = action_bounds(self.core.workspace)
        self._action_spec = specs.BoundedArray((3,), np.float64, low, high, name="grasp")
        self._reward = 0.0
        self._observables = self._make_observables(config)

    @property
    def root_entity(self) -> CellEntity:
        return self._cell

    @property
    def task_observables(self) -> OrderedDict:
        return self._observables

    @property
    def planner_rng(self) -> np.random.Generator | None:
        """The episode's planner generator (the harness's), for ``policies.MethodPolicy``."""
        return self.core.planner_rng

    def action_spec(self, physics: mjcf.Physics) -> specs.BoundedArray:
        return self._action_spec

    def initialize_episode(self, physics: mjcf.Physics, random_state: np.random.RandomState) -> None:
        seed = self.episode_seed if self.episode_seed is not None else int(random_state.randint(SEED_RANGE))
        self.core.reset(seed)
        self._reward = 0.0
        self._cell.mirror(physics, self.core)

    def before_step(self, physics: mjcf.Physics, action: np.ndarray, random_state: np.random.RandomState) -> None:
        self._reward = float(self.core.attempt(action).n_in_box)

    def after_step(self, physics: mjcf.Physics, random_state: np.random.RandomState) -> None:
        self._cell.mirror(physics, self.core)

    def get_reward(self, physics: mjcf.Physics) -> float:
        return self._reward

    def should_terminate_episode(self, physics: mjcf.Physics) -> bool:
        return self.core.termination is not None

    def get_discount(self, physics: mjcf.Physics) -> float:
        return 0.0 if self.core.terminated else 1.0

    def _make_observables(self, config: EnvConfig) -> OrderedDict:
        obs: OrderedDict = OrderedDict()
        if config.image:
            cam = D435_OVERHEAD
            obs["image"] = observable.MJCFCamera(self._cell.mjcf_model.find("camera", "overhead"),
                                                 height=cam.height, width=cam.width)
        cache: dict[str, Any] = {"tick": None}

        def value(key: str) -> Any:
            # One observation per control step: every observable reads the same arrays.
            def read(physics: mjcf.Physics) -> np.ndarray:
                if cache["tick"] != self.core.tick:
                    # No image from the core: MJCFCamera renders the mirror.
                    cache.update(tick=self.core.tick, arrays=self.core.arrays(image=False))
                return cache["arrays"][key]
            return read

        for prefix in ("", TRUE_PREFIX) if config.true_state else ("",):
            for name, (shape, dtype) in padded_shapes(config.max_objects, config.max_vertices).items():
                key = prefix + name
                if name == "vertices":
                    spec: specs.Array = specs.Array(shape, dtype, name=key)
                elif name == "ids":
                    spec = specs.BoundedArray(shape, dtype, -1, ID_MAX, name=key)
                else:
                    spec = specs.BoundedArray(shape, dtype, 0, 1, name=key)
                obs[key] = _Array(value(key), spec)
        for o in obs.values():
            o.enabled = True
        return obs


def make_environment(random_state: int | np.random.RandomState | None = None, episode_seed: int | None = None,
                     **kwargs: Any) -> composer.Environment:
    """The dm_env environment: keyword arguments are ``EnvConfig``'s;
    ``random_state`` seeds composer's generator (an int or a RandomState)."""
    task = DeclutterTask(EnvConfig.make(**kwargs), episode_seed)
    return composer.Environment(task, random_state=random_state, strip_singleton_obs_buffer_dim=True)
