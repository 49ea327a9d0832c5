"""Which world an episode runs in. The harness names a backend; this module
is the only place that knows how to build one.

- ``mujoco``: the simulated cell (``backends.mujoco.backend.MujocoBackend``).
- ``real``: the physical cell (``backends.real.make_real_backend``).
- ``package.module:factory``: any callable taking the keyword arguments
  ``object_set``, ``uncertainty`` and ``perception`` and returning a
  ``Backend``; for third-party worlds and tests.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping

from mogbench.backends.base import Backend, Uncertainty
from mogbench.errors import ConfigError
from mogbench.gripper import ROBOTIQ_2F85

BACKENDS = ("mujoco", "real")


def check_backend_name(name: str) -> None:
    if name not in BACKENDS and ":" not in name:
        raise ConfigError(f"unknown backend {name!r}; choose one of {', '.join(BACKENDS)} or give module:factory")


def cell_identity(name: str, options: Mapping[str, object] | None = None) -> str | None:
    """What identifies the simulated cell an episode runs in: the digest of the
    MuJoCo backend's materials (its defaults, or ``options["materials"]``'s
    file as it is now); None for any other backend."""
    if name != "mujoco":
        return None
    from mogbench.backends.mujoco import materials

    return materials.cell_digest(_materials_table(options or {}))


def _materials_table(options: Mapping[str, object]):
    """The MuJoCo backend's materials: ``options["materials"]``'s file, or None for the defaults."""
    from mogbench.backends.mujoco import materials

    return materials.load_materials(str(options["materials"])) if options.get("materials") else None


def mujoco_options(options: Mapping[str, object]):
    """The MuJoCo backend's options checked: (materials table or None, grip
    force [N], closing speed [m/s] or None for the default). A bad one is a
    ConfigError naming the field, raised before any world is built."""
    from mogbench.backends.mujoco import materials

    unknown = set(options) - {"materials", "grip_force", "grip_speed"}
    if unknown:
        raise ConfigError("backend_options: the mujoco backend takes materials, grip_force and grip_speed, "
                          f"not {sorted(unknown)}")
    table = _materials_table(options)
    force = options.get("grip_force", materials.GRIP_FORCE_N)
    flo, fhi = ROBOTIQ_2F85.grip_force_range
    if isinstance(force, bool) or not isinstance(force, int | float) or not flo <= force <= fhi:
        raise ConfigError(f"backend_options.grip_force: expected a grip force in {flo:g}-{fhi:g} N "
                          f"(the 2F-85's range), got {force!r}")
    speed = options.get("grip_speed")
    if speed is not None:
        lo, hi = ROBOTIQ_2F85.speed_range
        if isinstance(speed, bool) or not isinstance(speed, int | float) or not lo <= speed <= hi:
            raise ConfigError(f"backend_options.grip_speed: expected a closing speed in {lo:g}-{hi:g} m/s "
                              f"(the 2F-85's range), got {speed!r}")
    return table, float(force), None if speed is None else float(speed)


def make_backend(
    name: str,
    object_set: str,
    uncertainty: Uncertainty,
    perception: bool,
    options: Mapping[str, object] | None = None,
    record: bool = False,
) -> Backend:
    """``record``: keep what a replay needs (the MuJoCo cell's poses during each attempt)."""
    options = dict(options or {})
    check_backend_name(name)
    if name == "mujoco":
        from mogbench.backends.mujoco.backend import MujocoBackend

        table, force, speed = mujoco_options(options)
        return MujocoBackend(object_set, uncertainty, perception=perception, record=record,
                             grip_force=force, materials_table=table, grip_speed=speed)
    if name == "real":
        try:
            from mogbench.backends.real import make_real_backend  # type: ignore[attr-defined]
        except ImportError:
            raise ConfigError("the real backend is not available in this checkout yet") from None
        return make_real_backend(options.get("cell_config"), bool(options.get("live", False)),
                                 options.get("calibration"), dry_run_log=options.get("dry_run_log"))
    module, _, attr = name.partition(":")
    try:
        factory = getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as e:
        raise ConfigError(f"backend {name!r}: cannot import {attr!r} from {module!r} ({e})") from None
    return factory(object_set=object_set, uncertainty=uncertainty, perception=perception, **options)
