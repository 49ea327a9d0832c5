"""The simulated cell, built with MuJoCo's MjSpec from a scene file: the
table, the UR5 + 2F-85 at ``ROBOT_BASE_XY``, the packing box, the overhead
D435-like camera, and every object as an extruded convex prism with its own
mass and friction.

Collision bits (contype / conaffinity): static world 1 / 2|4, objects 2 /
1|2|4, gripper 4 / 2. So objects meet everything, the gripper meets objects,
table and box, and the arm links (visual only) and the gripper's own parts
meet nothing; no contact is computed that cannot matter.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from mogbench.camera import D435_OVERHEAD, CameraSpec
from mogbench.errors import BackendError
from mogbench.geometry.polygon import polygon_area, polygon_centroid
from mogbench.gripper import ROBOTIQ_2F85
from mogbench.paths import UR5_ROBOTIQ_DIR
from mogbench.scene.format import ROBOT_BASE_XY, Scene, SceneObject
from mogbench.state import ObjectState

from . import materials

ARM_MJCF = UR5_ROBOTIQ_DIR / "ur5_2f85.xml"
TIMESTEP = 0.002
GRASP_TIMESTEP = 0.001
"""Steps from the moment the jaws close until the release: whenever they
squeeze or carry objects. At 2 ms, squeezing a cluster sometimes shot prisms
off the table at metres per second (six such events of a Table II run,
replayed with 1 ms steps: five became ordinary grasps or misses, one
remained). The empty-handed transit and descent keep 2 ms."""
NOSLIP_ITERATIONS = materials.NOSLIP_ITERATIONS
NOSLIP_TOLERANCE = materials.NOSLIP_TOLERANCE

# Table top: z = 0, covering the camera view, the robot base and the box.
TABLE_X = (-0.75, 0.75)
TABLE_Y = (-0.75, 0.45)
TABLE_THICKNESS = 0.04

# Packing box beside the robot, outside the camera's view of the table
# (which ends at y = -0.38) and 0.43 m from the base axis.
BOX_CENTRE = (0.42, -0.50)
BOX_INNER = (0.20, 0.16)
BOX_WALL = 0.005
BOX_HEIGHT = 0.08

# An invisible floor a table's height below the top: what falls off the
# table comes to rest (and to sleep) instead of falling forever, and objects
# taken out of the box are stored on it far from the cell.
FLOOR_Z = -0.75
STORE_XY = (1.2, 0.8)
"""Corner of the 8 x 8 grid on the floor, beyond the table's +x edge, where
emptied-box objects are kept (inside the backend's 3 m sanity radius)."""
STORE_PITCH = 0.12

ACRYLIC_DENSITY = 1190.0
DEFAULT_HEIGHT = 0.02

ARM_JOINTS = ("shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3")
ARM_LINKS = (
    "ur5_base",
    "shoulder_link",
    "upper_arm_link",
    "forearm_link",
    "wrist_1_link",
    "wrist_2_link",
    "wrist_3_link",
    "gripper_base",
    "left_finger",
    "right_finger",
)
GRIPPER_GEOMS = ("housing", "left_finger_link", "left_pad", "right_finger_link", "right_pad")

# Ten saturated, well-separated hues (HSV hue in degrees, S = 0.85, V = 0.9),
# for colour segmentation against the light-grey table.
PALETTE_HUES = (0, 30, 55, 95, 140, 175, 205, 235, 275, 315)
TABLE_RGBA = (0.80, 0.80, 0.80, 1.0)
BOX_RGBA = (0.30, 0.29, 0.28, 1.0)
CONTACT_GAP_FOR_NEIGHBOURS = 0.015


def _hsv_to_rgb(h: float, s: float, v: float) -> tuple[float, float, float]:
    import colorsys

    return colorsys.hsv_to_rgb(h / 360.0, s, v)


PALETTE = tuple((*_hsv_to_rgb(h, 0.85, 0.9), 1.0) for h in PALETTE_HUES)


def object_colours(objects: Sequence[SceneObject | ObjectState]) -> dict[int, tuple[float, ...]]:
    """A palette colour per object id such that objects closer than 15 mm
    differ: greedy colouring in id order, each object taking the first
    palette entry, counted from ``id % 10``, that no earlier neighbour uses.
    Deterministic in the scene (ids and outlines)."""
    import shapely

    objs = sorted(objects, key=lambda o: o.id)
    polys = [shapely.Polygon(o.vertices) for o in objs]
    tree = shapely.STRtree(polys)
    colour_of: dict[int, int] = {}
    for k, o in enumerate(objs):
        near = tree.query(polys[k], predicate="dwithin", distance=CONTACT_GAP_FOR_NEIGHBOURS)
        used = {colour_of[objs[j].id] for j in near if objs[j].id in colour_of}
        for step in range(len(PALETTE)):
            c = (o.id + step) % len(PALETTE)
            if c not in used:
                break
        colour_of[o.id] = c
    return {i: PALETTE[c] for i, c in colour_of.items()}


def configure_options(spec: mujoco.MjSpec, noslip_iterations: int = NOSLIP_ITERATIONS,
                      noslip_tolerance: float = NOSLIP_TOLERANCE) -> None:
    """Solver settings under which object friction decides what is held
    (checked in tests/test_mujoco_friction.py): elliptic cones with
    impratio 10, 2 ms steps, Newton, multi-contact (on by default in MuJoCo
    >= 3.3), and sleeping for the resting clutter."""
    opt = spec.option
    opt.timestep = TIMESTEP
    opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    opt.impratio = 10.0
    opt.solver = mujoco.mjtSolver.mjSOL_NEWTON
    opt.iterations = 50
    opt.ls_iterations = 50  # fewer let the Newton line search stop early and launch small prisms
    # Soft contacts let friction creep at a speed ~ force / mass: 60 N on a
    # 5 g prism made held objects slide past each other (the jaws crept
    # shut by ~1 mm/s) until one was squeezed out and launched. The noslip
    # pass re-solves the friction forces without that regularisation,
    # inside the same friction cones, so Coulomb's limit is unchanged.
    opt.noslip_iterations = noslip_iterations
    opt.noslip_tolerance = noslip_tolerance
    opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_SLEEP)
    opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_MULTICCD)


def _prism_vertices(local: np.ndarray, height: float) -> list[float]:
    top = np.column_stack([local, np.full(len(local), height / 2)])
    bottom = np.column_stack([local, np.full(len(local), -height / 2)])
    return np.vstack([bottom, top]).ravel().tolist()


def add_prisms(
    spec: mujoco.MjSpec,
    objects: Sequence[SceneObject | ObjectState],
    friction: float | materials.PairMaterial,
    *,
    height: float = DEFAULT_HEIGHT,
    colours: dict[int, tuple[float, ...]] | None = None,
    asleep: bool = True,
) -> dict[int, str]:
    """Add each object as a free body ``obj_<id>`` holding one extruded
    convex prism resting on z = 0, carrying the object-object pair material
    (a bare ``float`` is a sliding friction with no edge patch: planners'
    own models use that). ``ObjectState`` entries (an observed state) get ``height`` and
    the mass of acrylic; ``SceneObject`` entries keep their own. With
    ``asleep`` the bodies start asleep (they are at rest), so untouched
    clutter costs nothing until something wakes it. Returns id -> body name."""
    pair = friction if isinstance(friction, materials.PairMaterial) else materials.PairMaterial(float(friction), 0.0)
    if not pair.mu > 0:
        raise BackendError(f"object friction must be positive, got {pair.mu!r}")
    colours = colours if colours is not None else object_colours(objects)
    _ensure_matte(spec)
    names: dict[int, str] = {}
    for o in objects:
        h = float(getattr(o, "height", height))
        v = np.asarray(o.vertices, float)
        c = polygon_centroid(v)
        mass = float(getattr(o, "mass", polygon_area(v) * h * ACRYLIC_DENSITY))
        mesh = spec.add_mesh()
        mesh.name = f"prism_{o.id}"
        mesh.uservert = _prism_vertices(v - c, h)
        body = spec.worldbody.add_body()
        body.name = f"obj_{o.id}"
        body.pos = [c[0], c[1], h / 2]
        if asleep:
            body.sleep = mujoco.mjtSleepPolicy.mjSLEEP_INIT
        body.add_freejoint().name = f"obj_{o.id}_free"
        g = body.add_geom()
        g.name = f"obj_{o.id}"
        g.type = mujoco.mjtGeom.mjGEOM_MESH
        g.meshname = mesh.name
        g.mass = mass
        g.friction = list(pair.friction)
        g.priority = materials.OBJECT_PRIORITY
        g.condim = pair.condim
        g.solref = list(pair.solref)
        g.solimp = list(pair.solimp)
        g.contype, g.conaffinity = 2, 1 | 2 | 4
        g.rgba = list(colours.get(o.id, PALETTE[o.id % len(PALETTE)]))
        g.material = "matte"
        names[o.id] = body.name
    return names


def _set_surface(g: mujoco.MjsGeom, pair: materials.PairMaterial) -> None:
    """A surface that objects meet: it outranks them, so its values are the pair's."""
    g.friction = list(pair.friction)
    g.condim = pair.condim
    g.priority = materials.SURFACE_PRIORITY
    g.solref = list(pair.solref)
    g.solimp = list(pair.solimp)


def _add_static_box(
    body: mujoco.MjsBody, name: str, half: Sequence[float], pos: Sequence[float], rgba, pair: materials.PairMaterial
) -> None:
    g = body.add_geom()
    g.name = name
    g.type = mujoco.mjtGeom.mjGEOM_BOX
    g.size = list(half)
    g.pos = list(pos)
    g.rgba = list(rgba)
    _set_surface(g, pair)
    g.contype, g.conaffinity = 1, 2 | 4
    g.material = "matte"


def add_table_and_box(spec: mujoco.MjSpec, table_pair: materials.PairMaterial = materials.FRICTIONAL.object_table) -> None:
    """Table, box and the invisible floor; table and box carry the object-table pair."""
    floor = spec.worldbody.add_geom()
    floor.name = "floor"
    floor.type = mujoco.mjtGeom.mjGEOM_PLANE
    floor.size = [0.0, 0.0, 1.0]  # infinite
    floor.pos = [0.0, 0.0, FLOOR_Z]
    floor.rgba = [0.0, 0.0, 0.0, 0.0]  # not rendered: the camera image is unchanged
    floor.contype, floor.conaffinity = 1, 2
    _set_surface(floor, table_pair)
    table = spec.worldbody.add_body()
    table.name = "table"
    cx, cy = (TABLE_X[0] + TABLE_X[1]) / 2, (TABLE_Y[0] + TABLE_Y[1]) / 2
    half = ((TABLE_X[1] - TABLE_X[0]) / 2, (TABLE_Y[1] - TABLE_Y[0]) / 2, TABLE_THICKNESS / 2)
    _add_static_box(table, "table_top", half, (cx, cy, -TABLE_THICKNESS / 2), TABLE_RGBA, table_pair)
    box = spec.worldbody.add_body()
    box.name = "box"
    box.pos = [BOX_CENTRE[0], BOX_CENTRE[1], 0.0]
    ix, iy = BOX_INNER[0] / 2, BOX_INNER[1] / 2
    w, hz = BOX_WALL / 2, BOX_HEIGHT / 2
    _add_static_box(box, "box_floor", (ix + BOX_WALL, iy + BOX_WALL, w), (0, 0, w), BOX_RGBA, table_pair)
    for k, (sx, sy, px, py) in enumerate(
        [(w, iy + BOX_WALL, ix + w, 0), (w, iy + BOX_WALL, -ix - w, 0), (ix, w, 0, iy + w), (ix, w, 0, -iy - w)]
    ):
        _add_static_box(box, f"box_wall_{k}", (sx, sy, hz), (px, py, hz), BOX_RGBA, table_pair)


def add_camera_and_lights(spec: mujoco.MjSpec, camera: CameraSpec = D435_OVERHEAD) -> None:
    """The overhead camera (MuJoCo cameras look along their -z with +y up,
    so the identity orientation gives image right = world +x, up = +y) and
    a shadowless overhead light, so that top faces are evenly lit."""
    cam = spec.worldbody.add_camera()
    cam.name = "overhead"
    cam.pos = list(camera.position)
    cam.fovy = camera.fovy_deg
    spec.visual.global_.offwidth = max(camera.width, 640)
    spec.visual.global_.offheight = max(camera.height, 480)
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.0, 0.0, 0.0]
    spec.visual.headlight.specular = [0.0, 0.0, 0.0]
    light = spec.worldbody.add_light()
    light.name = "overhead_light"
    light.pos = [0.0, 0.0, 2.0]
    light.dir = [0.0, 0.0, -1.0]
    light.type = mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    light.castshadow = False
    light.diffuse = [0.65, 0.65, 0.65]
    light.specular = [0.0, 0.0, 0.0]
    _ensure_matte(spec)


def _ensure_matte(spec: mujoco.MjSpec) -> None:
    if spec.material("matte") is None:
        mat = spec.add_material()
        mat.name = "matte"
        mat.specular = 0.0
        mat.shininess = 0.0
        mat.reflectance = 0.0


def _check_gripper_matches_spec(model: mujoco.MjModel) -> None:
    """The MJCF pads must be the pads of ``mogbench.gripper``."""
    g = ROBOTIQ_2F85
    pad = model.geom("left_pad")
    edge = present(model, PAD_EDGE_GEOMS[:1])
    radius = float(model.geom_size[edge[0], 0]) if edge else 0.0  # rounded edges: the box is narrower by it
    jr = model.jnt_range[model.joint("left_finger").id]
    checks = {
        "pad_width": (2 * (pad.size[1] + radius), g.pad_width),
        "pad_height": (2 * pad.size[2], g.pad_height),
        "max_opening": (2 * (abs(pad.pos[0]) - pad.size[0]), g.max_opening),
        "finger travel": (2 * jr[1], g.max_opening),
    }
    for what, (got, want) in checks.items():
        if abs(got - want) > 1e-6:
            raise BackendError(f"{ARM_MJCF}: gripper {what} is {got:.4f} m but mogbench.gripper says {want:.4f} m")


@dataclass(frozen=True)
class WorldHandles:
    """Indices into the compiled model, so the step loop never looks names up."""

    object_ids: tuple[int, ...]
    object_body: dict[int, int]
    object_qpos: dict[int, int]
    """Address of each object's free joint in qpos."""
    object_dof: dict[int, int]
    object_height: dict[int, float]
    object_geom_to_id: dict[int, int]
    with_arm: bool
    arm_qpos: np.ndarray
    arm_dof: np.ndarray
    finger_qpos: np.ndarray
    arm_pos_act: np.ndarray
    arm_vel_act: np.ndarray
    gripper_act: int
    gripper_geoms: frozenset[int]
    tcp_site: int
    pad_bottom_site: int
    camera: int


JAW_PADS = ("left_pad", "right_pad")
"""The two pads that face each other across the jaws: what holds a grasp."""
PAD_EDGE_GEOMS = tuple(f"{pad}_edge_{k}" for pad in JAW_PADS for k in (0, 1))
"""With rounded pad edges (``materials.CellMaterials.pad_edge_radius_m`` > 0), each pad's two vertical edges:
cylinders of that radius beside a box narrowed by it. A contact on one is a contact on its pad (``pad_of``)."""
PAD_GEOMS = (*JAW_PADS, "left_finger_link", "right_finger_link", "housing")
"""Gripper geoms that objects can touch: all carry the pads' rubber (the
links and housing are only reached by a prism already out of place)."""


def pad_of(name: str) -> str:
    """The jaw pad a pad part belongs to ('left_pad_edge_1' -> 'left_pad'); any other name unchanged."""
    return next((pad for pad in JAW_PADS if name.startswith(pad)), name)


def present(model: mujoco.MjModel, names: Sequence[str]) -> list[int]:
    """The ids of those of ``names`` that the compiled model has."""
    return [g for n in names if (g := mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n)) >= 0]


def round_pad_edges(spec: mujoco.MjSpec, radius_m: float, pair: materials.PairMaterial) -> None:
    """Give each pad's two vertical edges (those at the band's sides, parallel to the pad's height) the radius
    ``radius_m``: the box loses ``radius_m`` of half-width and a cylinder of that radius, flush with the pad's
    face, takes each edge's place. The pad keeps its 22 mm width and face; what changes is where a prism face
    inclined to the pad meets it: on a square edge the push is along the prism face's normal (a wedge held by
    friction), on a round one it turns towards the pad's normal as the prism rolls onto the face."""
    for pad_name, sign in (("left_pad", 1.0), ("right_pad", -1.0)):  # sign: the direction the pad's face faces
        pad = spec.geom(pad_name)
        hx, hy, hz = (float(v) for v in pad.size)
        x, y, z = (float(v) for v in pad.pos)
        face_x = x + sign * hx
        pad.size = [hx, hy - radius_m, hz]
        for k, side in enumerate((-1.0, 1.0)):
            g = pad.parent.add_geom()
            g.name = f"{pad_name}_edge_{k}"
            g.type = mujoco.mjtGeom.mjGEOM_CYLINDER  # its axis is the body's z: the pad's height
            g.size = [radius_m, hz, 0.0]
            g.pos = [face_x - sign * radius_m, y + side * (hy - radius_m), z]
            g.contype, g.conaffinity, g.group, g.density = pad.contype, pad.conaffinity, pad.group, 0.0
            g.rgba = list(pad.rgba)
            _set_surface(g, pair)


def build_spec(
    scene: Scene,
    object_set: str | materials.ObjectSetMaterials,
    with_arm: bool = True,
    cell: materials.CellMaterials = materials.DEFAULT_CELL_MATERIALS,
) -> mujoco.MjSpec:
    """The cell for ``scene``: the object set's pair materials (by name, from ``cell``, or given), and
    ``cell``'s gripper drive, pad edges and solver settings."""
    material = object_set if isinstance(object_set, materials.ObjectSetMaterials) else materials.object_material(object_set, cell)
    if with_arm:
        spec = mujoco.MjSpec.from_file(str(ARM_MJCF))
        spec.body("ur5_base").pos = [ROBOT_BASE_XY[0], ROBOT_BASE_XY[1], 0.0]
        for name in PAD_GEOMS:
            _set_surface(spec.geom(name), material.pad_object)
        # One motor drives both fingers: its reflected inertia on the closure
        # (sum of the finger travels) is half of each finger's armature.
        for name in ("left_finger", "right_finger"):
            spec.joint(name).armature = 2.0 * cell.drive_inertia_kg
        if cell.pad_edge_radius_m > 0:
            round_pad_edges(spec, cell.pad_edge_radius_m, material.pad_object)
    else:
        spec = mujoco.MjSpec()
    spec.modelname = "mogbench_cell"
    configure_options(spec, cell.noslip_iterations, cell.noslip_tolerance)
    add_camera_and_lights(spec)
    add_table_and_box(spec, material.object_table)
    add_prisms(spec, scene.objects, material.object_object)
    return spec


def build_world(
    scene: Scene,
    object_set: str | materials.ObjectSetMaterials,
    with_arm: bool = True,
    cell: materials.CellMaterials = materials.DEFAULT_CELL_MATERIALS,
) -> tuple[mujoco.MjModel, WorldHandles]:
    """Compile the cell for ``scene`` (``build_spec``)."""
    spec = build_spec(scene, object_set, with_arm, cell)
    try:
        model = spec.compile()
    except ValueError as e:
        raise BackendError(f"{scene.source}: MuJoCo could not build the world: {e}") from None
    return model, world_handles(model, scene, with_arm)


def world_handles(model: mujoco.MjModel, scene: Scene, with_arm: bool) -> WorldHandles:
    ids = tuple(o.id for o in scene.objects)
    body = {i: model.body(f"obj_{i}").id for i in ids}
    jnt = {i: model.body_jntadr[body[i]] for i in ids}
    if with_arm:
        _check_gripper_matches_spec(model)
        arm_qpos = np.array([model.jnt_qposadr[model.joint(j).id] for j in ARM_JOINTS])
        arm_dof = np.array([model.jnt_dofadr[model.joint(j).id] for j in ARM_JOINTS])
        finger_qpos = np.array([model.jnt_qposadr[model.joint(j).id] for j in ("left_finger", "right_finger")])
        pos_act = np.array([model.actuator(f"{j}_pos").id for j in ARM_JOINTS])
        vel_act = np.array([model.actuator(f"{j}_vel").id for j in ARM_JOINTS])
        grip, tcp, pad = model.actuator("gripper").id, model.site("tcp").id, model.site("pad_bottom").id
        ggeoms = frozenset([model.geom(g).id for g in GRIPPER_GEOMS] + present(model, PAD_EDGE_GEOMS))
    else:
        arm_qpos = arm_dof = finger_qpos = pos_act = vel_act = np.zeros(0, int)
        grip = tcp = pad = -1
        ggeoms = frozenset()
    return WorldHandles(
        object_ids=ids,
        object_body=body,
        object_qpos={i: int(model.jnt_qposadr[jnt[i]]) for i in ids},
        object_dof={i: int(model.jnt_dofadr[jnt[i]]) for i in ids},
        object_height={o.id: float(o.height) for o in scene.objects},
        object_geom_to_id={int(model.body_geomadr[body[i]]): i for i in ids},
        with_arm=with_arm,
        arm_qpos=arm_qpos,
        arm_dof=arm_dof,
        finger_qpos=finger_qpos,
        arm_pos_act=pos_act,
        arm_vel_act=vel_act,
        gripper_act=grip,
        gripper_geoms=ggeoms,
        tcp_site=tcp,
        pad_bottom_site=pad,
        camera=model.camera("overhead").id,
    )


_RENDERERS: dict[int, tuple[mujoco.MjModel, mujoco.Renderer]] = {}


def render_overhead(model: mujoco.MjModel, data: mujoco.MjData, camera: CameraSpec = D435_OVERHEAD) -> np.ndarray:
    """(H, W, 3) uint8 colour image from the ``overhead`` camera. Works
    headless with MUJOCO_GL=egl; one renderer is kept per model."""
    key = id(model)
    entry = _RENDERERS.get(key)
    if entry is None or entry[0] is not model:
        for k, (_, r) in list(_RENDERERS.items()):
            r.close()
            del _RENDERERS[k]
        try:
            renderer = mujoco.Renderer(model, height=camera.height, width=camera.width)
        except Exception as e:  # GL context creation errors come in several types
            raise BackendError(f"cannot render the overhead camera (set MUJOCO_GL=egl on a headless machine): {e}") from None
        _RENDERERS[key] = (model, renderer)
    renderer = _RENDERERS[key][1]
    renderer.update_scene(data, camera="overhead")
    return renderer.render().copy()
