"""mogbench: a benchmark suite for planar frictional multi-object grasping.

Implements the system of Agboh et al., "Learning to Efficiently Plan Robust
Frictional Multi-Object Grasps" (IROS 2023). Data flows one way:

    scene -> state -> planner -> grasp -> backend -> outcome -> metrics
"""

# Before anything loads numpy: the same kernels on every x86-64 machine (numerics.py).
from mogbench.numerics import pin_kernels

pin_kernels()

from mogbench.grasp import Grasp  # noqa: E402
from mogbench.gripper import ROBOTIQ_2F85, GripperSpec  # noqa: E402
from mogbench.state import ObjectState, State  # noqa: E402

__version__ = "0.1.0"

__all__ = ["Grasp", "GripperSpec", "ROBOTIQ_2F85", "ObjectState", "State", "__version__"]
