"""The backend interface: the one boundary between the harness and a world,
simulated (``backends.mujoco``) or physical (``backends.real``).

The harness only ever calls these methods, so it never knows which world it
drives. A backend decides what the planner sees (``observe``) and reads what
a grasp did from the world itself (``execute``), never from a prediction.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from mogbench.grasp import Grasp
from mogbench.scene.format import Scene
from mogbench.state import State


@dataclass(frozen=True)
class Observation:
    state: State
    """What the planner may see: true, perturbed, or recovered from pixels."""
    image: np.ndarray | None = None
    """Overhead colour image (H, W, 3) uint8, when the backend rendered one."""
    perception_time_s: float = 0.0
    """Robot-clock time the observation cost (camera capture and processing)."""


@dataclass(frozen=True)
class Outcome:
    """What one pick attempt did, read from the world after the attempt."""

    in_box: tuple[int, ...]
    """Ids of objects that ended in the packing box."""
    execution_time_s: float
    """Robot time of the attempt: motion, gripper action, perception."""
    failure: str | None = None
    """None if at least one object reached the box, else a short reason."""
    left_table: tuple[int, ...] = ()
    """Ids of objects that fell off the table or out of the workspace (not in the box)."""
    pushed: tuple[int, ...] = ()
    """Ids of objects still on the table that moved more than 5 mm."""
    toppled: tuple[int, ...] = ()
    """Ids of objects still on the table that are no longer resting on their base."""
    final_opening_m: float | None = None
    """Jaw opening when the lift ended (before release)."""
    commanded: Grasp | None = None
    """The grasp as planned."""
    executed: Grasp | None = None
    """The grasp as executed, after control noise."""
    extra: dict = field(default_factory=dict)

    @property
    def n_in_box(self) -> int:
        return len(self.in_box)

    def to_json(self) -> dict:
        return {
            "in_box": list(self.in_box),
            "execution_time_s": round(float(self.execution_time_s), 6),
            "failure": self.failure,
            "left_table": list(self.left_table),
            "pushed": list(self.pushed),
            "toppled": list(self.toppled),
            "final_opening_m": None if self.final_opening_m is None else round(float(self.final_opening_m), 6),
            "commanded": None if self.commanded is None else self.commanded.to_json(),
            "executed": None if self.executed is None else self.executed.to_json(),
            **({"extra": self.extra} if self.extra else {}),
        }


@dataclass(frozen=True)
class Uncertainty:
    """Disagreement between planner and world (paper Sec. VII-A, (ii))."""

    sigma_x: float = 0.002
    """Std of each object's observed position, per axis [m]."""
    sigma_u_xy: float = 0.002
    """Std of the executed grasp position, per axis [m]."""
    sigma_u_theta: float = float(np.deg2rad(2.0))
    """Std of the executed grasp orientation [rad]."""

    @staticmethod
    def none() -> Uncertainty:
        return Uncertainty(0.0, 0.0, 0.0)


@runtime_checkable
class Backend(Protocol):
    """A world the harness can declutter."""

    name: str

    def reset(self, scene: Scene, random_state: np.random.Generator) -> None:
        """Put the world in the scene's initial state. All randomness of the
        episode (observation and control noise) is drawn from random_state."""

    def observe(self) -> Observation:
        """Look at the table: the objects still on it, as the planner may see them."""

    def execute(self, grasp: Grasp) -> Outcome:
        """Run one pick attempt (approach, close, lift, move over the box,
        release) and report what the world says happened."""

    def objects_on_table(self) -> int:
        """How many objects are still on the table, by the world's own account
        (the simulator's state, or the camera). Used for the clearing check."""

    def robot_time_s(self) -> float:
        """Robot time elapsed since reset."""

    def close(self) -> None:
        """Release resources; safe to call twice."""
