"""The physics model a planner can consult: a gripper-only MuJoCo model of the
*observed* state, in which a candidate grasp is rolled out (close the jaws,
lift) to predict which objects it picks. Used by the Frictionless MOG
baseline (Agboh et al., ISRR 2022), which "uses a physics simulator (Mujoco)
to find grasps" (paper Sec. VII-B.3).

The model is built only from the planner's ``State`` (observed polygons) and
its own assumptions: prisms of the object set's nominal height and acrylic
density (``add_prisms`` defaults), the friction the planner believes in, and
the 2F-85's geometry from ``mogbench.gripper``. No arm, no box, no true state.
Only objects near the group are modelled: farther ones cannot touch the jaws
during a close-and-lift.

Its contacts are its own too (``sim_contacts``), not the cell's materials:
the planner knows neither the true state nor the pair frictions and contact
stiffnesses that a materials file (``--materials``) gives the world it is
tested in, so changing the cell changes what its plans meet, not the plans.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mogbench.backends.mujoco.materials import CONTACT_DMAX, CONTACT_SOLIMP_WIDTH_M, CONTACT_TIMECONST_S, PairMaterial
from mogbench.gripper import ROBOTIQ_2F85, GripperSpec
from mogbench.state import State

SIM_MU = 0.05
"""Friction of the planner's model. The prior work plans for frictionless
objects; 0.05 is as low as MuJoCo's soft contacts hold a lifted prism without
creeping (see backends.mujoco.materials), so the model stays close to that
assumption while still able to lift what is squeezed between the pads."""

SIM_CONTACT_SOURCE = ("the planner's frictionless-world model (Frictionless MOG, ISRR 2022): "
                      "no edge patch, the cell's default contact stiffness for every pair")


def sim_contacts(mu: float = SIM_MU) -> PairMaterial:
    """Every contact of the rollout model (the objects carry the highest
    priority there, so their values decide each pair): sliding friction
    ``mu``, no edge patch (a frictionless world has no torsional or rolling
    resistance either), and one contact stiffness for all pairs, the cell's
    defaults for pads and table (time constant, dmax 0.995 and impedance
    width). The cell gives object-object pairs dmax 0.9975 because two taped
    prisms have less mass to sink into each other than a pad has
    (``materials.OBJECT_OBJECT_DMAX``); the planner's model keeps the one
    value (docs/harness.md, "Frictionless MOG's rollouts", measures what the
    other would change)."""
    return PairMaterial(mu, 0.0, source=SIM_CONTACT_SOURCE, contact_timeconst_s=CONTACT_TIMECONST_S,
                        contact_dmax=CONTACT_DMAX, contact_width_m=CONTACT_SOLIMP_WIDTH_M)


GRIP_FORCE_N = 60.0
"""The gripper's force setting (the same moderate setting the cell uses)."""

PAD_CLEARANCE_M = 0.002
"""Pad bottoms this far above the table, as in the cell's approach."""

NEIGHBOUR_RADIUS_M = 0.08
"""Objects whose centroid is within this of the group's centroid are modelled."""

LIFT_M = 0.08
CLOSE_S = 0.70
"""Long enough to close fully at the 2F-85's top speed (85 mm at 150 mm/s) and settle."""
STALL_SPEED_M_S = 0.002
STALL_LAG_M = 0.003
STALL_STEPS = 25
"""The close ends early once both jaws have rested this many steps (50 ms)
this far behind their targets: they hold what they will hold."""
LIFT_S = 0.40
LIFTED_Z_M = 0.04
"""An object whose centre rose this far counts as picked."""


@dataclass(frozen=True)
class Prediction:
    lifted: tuple[int, ...]
    """Ids of the objects the rollout ended holding off the table."""


class SimPredictor:
    """Rolls out grasps on one observed state around one group."""

    def __init__(self, state: State, group: tuple[int, ...], gripper: GripperSpec = ROBOTIQ_2F85,
                 mu: float = SIM_MU) -> None:
        import mujoco

        from mogbench.backends.mujoco.world import add_prisms, configure_options

        centre = np.mean([state.by_id(i).centroid for i in group], axis=0)
        near = [o for o in state.objects
                if o.id in group or np.linalg.norm(o.centroid - centre) < NEIGHBOUR_RADIUS_M]
        self.gripper = gripper
        spec = mujoco.MjSpec()
        configure_options(spec)
        # No sleeping: a rollout is short, and a mocap-driven jaw does not
        # wake the island of objects it squeezes.
        spec.option.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_SLEEP)
        # No noslip pass: it stops the slow creep of squeezed prisms (~1 mm/s)
        # over a pick cycle of seconds, which a ~1 s rollout cannot see. On
        # 109 benchmark rollouts it changed 2 predictions and cost 30 % more.
        spec.option.noslip_iterations = 0
        floor = spec.worldbody.add_geom()
        floor.name = "table"
        floor.type = mujoco.mjtGeom.mjGEOM_PLANE
        floor.size = [1.0, 1.0, 0.01]
        floor.contype, floor.conaffinity = 1, 2  # objects only: the pads hover above it
        self.bodies = add_prisms(spec, near, sim_contacts(mu), asleep=False)
        self._add_gripper(spec, gripper)
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self._mj = mujoco
        self._hand_q = [self.model.joint(n).qposadr[0] for n in ("hand_x", "hand_y", "hand_z", "hand_yaw")]
        self._obj_z = {i: self.model.body(name).id for i, name in self.bodies.items()}
        self._finger_q = [self.model.joint(f"{side}_slide").qposadr[0] for side in ("left", "right")]
        self._finger_v = [self.model.joint(f"{side}_slide").dofadr[0] for side in ("left", "right")]
        self._close_steps = int(CLOSE_S / self.model.opt.timestep)
        self._lift_steps = int(LIFT_S / self.model.opt.timestep)

    @staticmethod
    def _add_gripper(spec, g: GripperSpec) -> None:
        import mujoco

        # The hand is driven through joints, not as a mocap body: a mocap body
        # has no velocity, and velocity-level friction would let the objects
        # slip out of jaws that are only teleported upwards.
        hand = spec.worldbody.add_body()
        hand.name = "hand"
        hand.gravcomp = 1.0
        for name, kind, axis, kp in (("hand_x", "slide", (1, 0, 0), 2e4), ("hand_y", "slide", (0, 1, 0), 2e4),
                                     ("hand_z", "slide", (0, 0, 1), 2e4), ("hand_yaw", "hinge", (0, 0, 1), 200.0)):
            j = hand.add_joint()
            j.name = name
            j.type = mujoco.mjtJoint.mjJNT_SLIDE if kind == "slide" else mujoco.mjtJoint.mjJNT_HINGE
            j.axis = list(axis)
            a = spec.add_actuator()
            a.name = name
            a.target = name
            a.trntype = mujoco.mjtTrn.mjTRN_JOINT
            a.set_to_position(kp=kp, kv=2 * math.sqrt(kp * g.mass))
        body = hand.add_geom()
        body.name = "hand_mass"
        body.type = mujoco.mjtGeom.mjGEOM_SPHERE
        body.size = [0.01, 0, 0]
        body.pos = [0.0, 0.0, 0.08]
        body.mass = g.mass
        body.contype, body.conaffinity = 0, 0
        half_open = g.max_opening / 2
        for side, sign in (("left", -1.0), ("right", 1.0)):
            finger = hand.add_body()
            finger.name = f"{side}_finger"
            finger.gravcomp = 1.0
            finger.pos = [sign * (half_open + g.finger_thickness / 2), 0.0, 0.0]
            j = finger.add_joint()
            j.name = f"{side}_slide"
            j.type = mujoco.mjtJoint.mjJNT_SLIDE
            j.axis = [-sign, 0.0, 0.0]  # positive travel closes the jaws
            j.range = [0.0, half_open]
            j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
            j.damping = [20.0, 0.0, 0.0]
            pad = finger.add_geom()
            pad.name = f"{side}_pad"
            pad.type = mujoco.mjtGeom.mjGEOM_BOX
            pad.size = [g.finger_thickness / 2, g.pad_width / 2, g.pad_height / 2]
            pad.mass = 0.05
            pad.contype, pad.conaffinity = 4, 2
            a = spec.add_actuator()
            a.name = f"{side}_close"
            a.target = j.name
            a.trntype = mujoco.mjtTrn.mjTRN_JOINT
            a.set_to_position(kp=3000.0, kv=0.0)
            a.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            a.forcerange = [-GRIP_FORCE_N, GRIP_FORCE_N]

    def rollout(self, x: float, y: float, theta: float) -> Prediction:
        """Place the open jaws at the grasp, close them, lift; report what rose."""
        mj, m, d = self._mj, self.model, self.data
        mj.mj_resetData(m, d)
        z0 = PAD_CLEARANCE_M + self.gripper.pad_height / 2
        pose = np.array([x, y, z0, theta])  # the hand's local x is the closing axis
        d.qpos[self._hand_q] = pose
        d.ctrl[:4] = pose
        mj.mj_forward(m, d)
        start_z = {i: float(d.xpos[b][2]) for i, b in self._obj_z.items()}
        # The jaw targets move at the gripper's speed, so the pads meet the
        # objects at a real closing speed instead of slamming into them.
        half_open = self.gripper.max_opening / 2
        per_step = self.gripper.speed_range[1] / 2 * m.opt.timestep
        still = 0
        # Plain floats and ints in the loop (it runs ~350 times a rollout and
        # numpy's per-call overhead is comparable to a step of this model).
        (q0, q1), (v0, v1) = (int(i) for i in self._finger_q), (int(i) for i in self._finger_v)
        qpos, qvel, ctrl = d.qpos, d.qvel, d.ctrl
        for k in range(self._close_steps):
            target = min(half_open, (k + 1) * per_step) + 0.01
            ctrl[4] = ctrl[5] = target
            mj.mj_step(m, d)
            # Both jaws at rest well short of their targets: they are
            # squeezing something and the rest of the close would only wait.
            resting = max(abs(float(qvel[v0])), abs(float(qvel[v1]))) < STALL_SPEED_M_S
            blocked = min(target - float(qpos[q0]), target - float(qpos[q1])) > STALL_LAG_M
            still = still + 1 if resting and blocked else 0
            if still >= STALL_STEPS:
                break
        if d.qpos[self._finger_q].min() > half_open - 1e-4:
            return Prediction(())  # the jaws closed on nothing: no lift needed to know
        for k in range(self._lift_steps):
            ctrl[2] = z0 + LIFT_M * (k + 1) / self._lift_steps
            mj.mj_step(m, d)
        lifted = tuple(sorted(i for i, b in self._obj_z.items() if d.xpos[b][2] - start_z[i] > LIFTED_Z_M))
        return Prediction(lifted)
