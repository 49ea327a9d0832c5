"""``MujocoBackend``: the simulated UR5 + 2F-85 cell behind the Backend
protocol. Physics decides what a grasp picks; the planner sees the true
state perturbed by sigma_x (or what perception recovers from a render), and
the executed grasp is the commanded one perturbed by sigma_u.
"""

from __future__ import annotations

import math
from dataclasses import replace

import mujoco
import numpy as np

from mogbench.backends.base import Observation, Outcome, Uncertainty
from mogbench.camera import D435_OVERHEAD
from mogbench.errors import BackendError, ConfigError
from mogbench.geometry.polygon import polygon_centroid
from mogbench.grasp import Grasp
from mogbench.scene.format import ROBOT_BASE_XY, Scene, Workspace
from mogbench.state import ObjectState, State

from . import materials
from .kinematics import IKError
from .outcome import TABLE_AREA, ObjectPlacement, classify, in_box, on_table, reachable_area
from .gripper_control import GripperRequest
from .pick import Cell, PhaseCost, run_pick_cycle
from .watcher import Periodic
from .timing import DEFAULT_TIME_MODEL, TimeModel
from .world import (ARM_LINKS, FLOOR_Z, PAD_EDGE_GEOMS, PAD_GEOMS, STORE_PITCH, STORE_XY, build_world, present,
                    render_overhead)

RECORD_HZ = 15.0

Poses = dict[str, tuple[np.ndarray, np.ndarray]]


class MujocoBackend:
    name = "mujoco"

    def __init__(
        self,
        object_set: str = "frictional",
        uncertainty: Uncertainty = Uncertainty(),
        perception: bool = False,
        record: bool = False,
        time_model: TimeModel = DEFAULT_TIME_MODEL,
        grip_force: float = materials.GRIP_FORCE_N,
        materials_table: materials.CellMaterials | None = None,
        grip_speed: float | None = None,
    ) -> None:
        """``materials_table``: the contact materials per object set and the
        gripper drive (default ``materials.DEFAULT_CELL_MATERIALS``; a lab's
        own from ``materials.load_materials``). ``grip_speed``: the closing
        speed requested of the 2F-85 [m/s] (its rSP register, 20-150 mm/s),
        instead of ``time_model``'s."""
        if grip_speed is not None:
            time_model = replace(time_model, gripper_close_speed=float(grip_speed))
        self.material = materials.object_material(object_set, materials_table)
        self.cell_materials = materials_table or materials.DEFAULT_CELL_MATERIALS
        # Refuse a gripper setting outside the 2F-85's ranges before anything is simulated.
        for speed in (time_model.gripper_close_speed, time_model.gripper_open_speed):
            GripperRequest.make(0.0, speed, grip_force)
        for f in ("sigma_x", "sigma_u_xy", "sigma_u_theta"):
            v = getattr(uncertainty, f)
            if not (math.isfinite(v) and v >= 0):
                raise ConfigError(f"uncertainty {f} must be a non-negative number, got {v!r}")
        self.object_set = object_set
        self.uncertainty = uncertainty
        self.perception = perception
        self.record = record
        self.time_model = time_model
        self.grip_force = grip_force
        self._cell: Cell | None = None
        self._trajectory: list[tuple[float, Poses]] = []

    # --- Backend protocol ------------------------------------------------------------------

    def reset(self, scene: Scene, random_state: np.random.Generator) -> None:
        model, handles = build_world(scene, self.material, cell=self.cell_materials)
        data = mujoco.MjData(model)
        self.scene, self.model, self.data, self.h = scene, model, data, handles
        self._area = reachable_area(scene.workspace)
        self._rng = random_state
        self._cell = Cell(model, data, handles, ROBOT_BASE_XY, self.time_model, self.grip_force,
                          (Periodic(self._record_sample, 1.0 / RECORD_HZ),))
        try:
            self._cell.place_arm(self._cell.home_q())
        except IKError as e:
            raise BackendError(f"the UR5 cannot reach its home pose above the box: {e}") from None
        self._robot_time = 0.0
        self._pending_perception = 0.0
        self._trajectory = []
        self._recording = False
        # prism vertices (top and bottom) in each body frame, to read outlines back
        self._local = {}
        for o in scene.objects:
            c = polygon_centroid(o.vertices)
            loc = o.vertices - c
            self._local[o.id] = np.vstack(
                [np.column_stack([loc, np.full(len(loc), z)]) for z in (-o.height / 2, o.height / 2)]
            )
        # bounding radius about the body origin (the centroid), toppled or not
        self._radius = {i: float(np.linalg.norm(v, axis=1).max()) for i, v in self._local.items()}
        self._pose_bodies = {"table": model.body("table").id, "box": model.body("box").id}
        self._pose_bodies.update({f"obj_{i}": handles.object_body[i] for i in handles.object_ids})
        self._pose_bodies.update({n: model.body(n).id for n in ARM_LINKS})

    def observe(self) -> Observation:
        self._require()
        image = None
        if self.perception:
            from mogbench.perception import recover_state

            image = render_overhead(self.model, self.data, D435_OVERHEAD)
            height = max(o.height for o in self.scene.objects)
            state = recover_state(image, D435_OVERHEAD, height)
        else:
            state = self._perturbed(self.true_state())
        dt = self.time_model.perception_s
        self._robot_time += dt
        self._pending_perception += dt
        return Observation(state=state, image=image, perception_time_s=dt)

    def execute(self, grasp: Grasp) -> Outcome:
        cell = self._require()
        commanded = Grasp(float(grasp[0]), float(grasp[1]), float(grasp[2]))
        perception_s, self._pending_perception = self._pending_perception, 0.0
        self._trajectory = []
        if not all(math.isfinite(v) for v in commanded):
            return self._no_motion(commanded, None, perception_s, f"grasp {tuple(commanded)} is not finite")
        area = self._area
        if not area.contains(np.array([commanded.x, commanded.y]))[0]:
            return self._no_motion(
                commanded,
                None,
                perception_s,
                f"grasp centre ({commanded.x:.3f}, {commanded.y:.3f}) is outside the reachable area "
                f"x {list(area.x)}, y {list(area.y)}",
            )
        u = self.uncertainty
        noise = self._rng.normal(0.0, 1.0, 3) * np.array([u.sigma_u_xy, u.sigma_u_xy, u.sigma_u_theta])
        executed = Grasp(commanded.x + noise[0], commanded.y + noise[1], commanded.theta + noise[2])
        before = ObjectPlacement.read(self.data, self.h)
        band = self._in_band_fractions(executed)
        snapshot = _copy_data(self.model, self.data)
        t0 = float(self.data.time)
        self._attempt_t0 = (self._robot_time, t0)
        self._recording = self.record
        if self._recording:
            self._record_sample(self.data)
        try:
            log = run_pick_cycle(cell, executed)
        except IKError as e:
            self._recording = False
            return self._no_motion(commanded, executed, perception_s, f"unreachable: {e}")
        finally:
            self._recording = False
        motion_s = float(self.data.time) - t0
        self._robot_time += motion_s
        extra: dict = {"motion_s": round(motion_s, 4), "perception_s": round(perception_s, 4)}
        extra["phases"] = [(name, round(t - t0, 4)) for name, t in log.phases]
        extra["peak_object_speed_closing_m_s"] = round(log.peak_object_speed_closing_m_s, 4)
        extra["in_band_area_fraction"] = band
        extra["lifted"] = [int(i) for i in log.lifted]  # held at the end of the lift: drops are told from pushes
        if log.grasp_status is not None:
            extra["gripper_status"] = log.grasp_status.name.lower()
        if log.abort is not None and log.abort.kind == "unstable":
            # The world after a blow-up is meaningless: go back to the state before the attempt.
            mujoco.mj_copyData(self.data, self.model, snapshot)
            after = before
        else:
            after = ObjectPlacement.read(self.data, self.h)
        cls = classify(before, after, self.h, self._area)
        self._empty_box(after)
        failure = None
        if not cls.in_box:
            if log.abort is not None:
                failure = log.abort.reason
            elif not log.lifted:
                closed = log.final_opening_m is not None and log.final_opening_m < 0.001
                failure = "jaws closed on nothing" if closed else "nothing was lifted"
            else:
                failure = f"dropped object(s) {list(log.lifted)} before the box"
        elif log.abort is not None:
            extra["abort"] = log.abort.reason
        return Outcome(
            in_box=cls.in_box,
            execution_time_s=motion_s + perception_s,
            failure=failure,
            left_table=cls.left_table,
            pushed=cls.pushed,
            toppled=cls.toppled,
            final_opening_m=log.final_opening_m,
            commanded=commanded,
            executed=executed,
            extra=extra,
        )

    def objects_on_table(self) -> int:
        """Objects still within reach: those beyond it are lost, like fallen ones."""
        self._require()
        return len(self._on_table_ids(self._area))

    def robot_time_s(self) -> float:
        return self._robot_time if self._cell is not None else 0.0

    def close(self) -> None:
        self._cell = None
        self.model = self.data = None  # type: ignore[assignment]

    # --- beyond the protocol: state, replay -------------------------------------------------

    @property
    def cell(self) -> Cell:
        """The current episode's pick cycle driver (a new one at every reset), for
        ``Cell.watch``: the validation suite's probes and ``mogbench explain`` watch it."""
        return self._require()

    def true_state(self) -> State:
        """The objects on the table top as they are, outlines from their poses
        (a toppled one as the convex hull of its projected prism). Objects
        pushed beyond reach are included: the camera sees them and grasps
        must not land on them."""
        self._require()
        return State(tuple(self._object_state(oid) for oid in self._on_table_ids(TABLE_AREA)))

    def _object_state(self, oid: int) -> ObjectState:
        """Object ``oid``'s outline on the table from its pose (a toppled one:
        the convex hull of its projected prism)."""
        b = self.h.object_body[oid]
        r = self.data.xmat[b].reshape(3, 3)
        pts = self._local[oid] @ r.T + self.data.xpos[b]
        if r[2, 2] > 0.999:  # upright: the bottom face is the outline
            return ObjectState(oid, pts[: len(pts) // 2, :2])
        from shapely import MultiPoint

        return ObjectState(oid, np.asarray(MultiPoint(pts[:, :2]).convex_hull.exterior.coords)[:-1])

    def body_poses(self) -> Poses:
        """World pose (pos, quat w-x-y-z) of the table, box, objects, arm links and gripper."""
        self._require()
        return {n: (self.data.xpos[b].copy(), self.data.xquat[b].copy()) for n, b in self._pose_bodies.items()}

    def last_trajectory(self) -> list[tuple[float, Poses]]:
        """(robot time, body poses) sampled at ~15 Hz during the last execute()
        when the backend was made with record=True; otherwise empty."""
        return list(self._trajectory)

    def set_object_friction(self, mu: float) -> None:
        """Override the object-object friction coefficient in the running world."""
        self.set_pair_friction("object-object", mu)

    def set_pair_friction(self, pair_class: str, mu: float) -> None:
        """Override one pair class's sliding friction in the running world
        (for friction studies and tests; the materials fix it otherwise)."""
        self._require()
        if not (math.isfinite(mu) and mu > 0):
            raise ConfigError(f"friction coefficient must be positive, got {mu!r}")
        m = self.model
        if pair_class == "object-object":
            geoms = list(self.h.object_geom_to_id)
        elif pair_class == "pad-object":
            geoms = present(m, (*PAD_GEOMS, *PAD_EDGE_GEOMS))
        elif pair_class == "object-table":
            geoms = [g for g in range(m.ngeom) if m.geom(g).name in ("table_top", "floor")
                     or m.geom(g).name.startswith("box_")]
        else:
            raise ConfigError(f"unknown pair class {pair_class!r}; choose one of {', '.join(materials.PAIR_CLASSES)}")
        m.geom_friction[geoms, 0] = mu

    def render(self) -> np.ndarray:
        self._require()
        return render_overhead(self.model, self.data, D435_OVERHEAD)

    def phase_costs(self) -> dict[str, PhaseCost]:
        """CPU, steps and simulated time per phase of the pick cycle since the
        last reset (``bench sim`` reports them)."""
        return dict(self._require().phase_costs)

    # --- internals -------------------------------------------------------------------------

    def _require(self) -> Cell:
        if self._cell is None:
            raise BackendError("MujocoBackend: call reset(scene, random_state) first")
        return self._cell

    def _on_table_ids(self, area: Workspace) -> list[int]:
        h = self.h
        pos = self.data.xpos[[h.object_body[i] for i in h.object_ids]]
        heights = np.array([h.object_height[i] for i in h.object_ids])
        return [i for i, on in zip(h.object_ids, on_table(pos, heights, area)) if on]

    def _in_band_fractions(self, executed: Grasp) -> dict[str, float]:
        """For the objects that reach into the executed grasp's pad band: the
        fraction of each one's area inside it, read from the true state."""
        from mogbench.geometry.jaws import in_band_area_fraction, to_grasp_frame
        from mogbench.gripper import ROBOTIQ_2F85 as g

        # Only objects with a vertex between the open jaws can be squeezed. A
        # bounding circle first rules out most of the table (the outlines of
        # 58 objects cost more than the rest of the bookkeeping of an attempt).
        h = self.h
        ids = self._on_table_ids(TABLE_AREA)
        pos = self.data.xpos[[h.object_body[i] for i in ids], :2]
        u = to_grasp_frame(pos, executed.x, executed.y, executed.theta)[0]
        reach = np.array([self._radius[i] for i in ids])
        near = []
        for oid in (i for i, ui, ri in zip(ids, u, reach) if abs(ui) - ri <= g.max_opening / 2 + 1e-6):
            o = self._object_state(oid)
            if np.abs(to_grasp_frame(o.vertices, executed.x, executed.y, executed.theta)[0]).min() <= g.max_opening / 2:
                near.append(o)
        frac = in_band_area_fraction([o.vertices for o in near], tuple(executed), g.pad_width)
        return {str(o.id): round(float(f), 3) for o, f in zip(near, frac) if f > 0}

    def _perturbed(self, state: State) -> State:
        s = self.uncertainty.sigma_x
        if s == 0:
            return state
        shifts = self._rng.normal(0.0, s, (len(state), 2))
        return State(tuple(ObjectState(o.id, o.vertices + d) for o, d in zip(state.objects, shifts)))

    def _empty_box(self, placement: ObjectPlacement) -> None:
        """Take every object that is in the box out of the simulation, as an
        operator emptying the box would: once counted, it can no longer
        matter to the table, but a pile of up to 58 prisms, woken by every
        drop, made late attempts three times slower to simulate. Each goes
        to its own spot on the floor, far from the cell, where it sleeps."""
        m, d, h = self.model, self.data, self.h
        for k in np.flatnonzero(in_box(placement.pos)):
            oid = h.object_ids[k]
            qa, da = h.object_qpos[oid], h.object_dof[oid]
            d.qpos[qa : qa + 3] = (STORE_XY[0] + STORE_PITCH * (k % 8), STORE_XY[1] + STORE_PITCH * (k // 8),
                                   FLOOR_Z + h.object_height[oid] / 2)
            d.qpos[qa + 3 : qa + 7] = (1.0, 0.0, 0.0, 0.0)
            d.qvel[da : da + 6] = 0.0
        mujoco.mj_forward(m, d)

    def _no_motion(self, commanded: Grasp, executed: Grasp | None, perception_s: float, reason: str) -> Outcome:
        return Outcome(
            in_box=(),
            execution_time_s=perception_s,
            failure=reason,
            commanded=commanded,
            executed=executed,
            extra={"motion_s": 0.0, "perception_s": round(perception_s, 4)},
        )

    def _record_sample(self, data: mujoco.MjData) -> None:
        if not self._recording:
            return
        t_robot, t_sim = self._attempt_t0
        t = t_robot + float(data.time) - t_sim
        poses = {n: (data.xpos[b].copy(), data.xquat[b].copy()) for n, b in self._pose_bodies.items()}
        self._trajectory.append((t, poses))


def _copy_data(model: mujoco.MjModel, data: mujoco.MjData) -> mujoco.MjData:
    snap = mujoco.MjData(model)
    mujoco.mj_copyData(snap, model, data)
    return snap
