"""mogbench: a benchmark suite for planar frictional multi-object grasping.

Implements the system of Agboh et al., "Learning to Efficiently Plan Robust
Frictional Multi-Object Grasps" (IROS 2023). Data flows one way:

    scene -> state -> planner -> grasp -> backend -> outcome -> metrics
"""

from mogbench.grasp import Grasp
from mogbench.gripper import ROBOTIQ_2F85, GripperSpec
from mogbench.state import ObjectState, State

__version__ = "0.1.0"

__all__ = ["Grasp", "GripperSpec", "ROBOTIQ_2F85", "ObjectState", "State", "__version__"]
