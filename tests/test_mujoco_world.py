import mujoco
import numpy as np
import pytest

from mogbench.backends.mujoco import materials
from mogbench.backends.mujoco.world import PALETTE, add_prisms, build_world, object_colours, render_overhead
from mogbench.camera import D435_OVERHEAD
from mogbench.errors import ConfigError
from mogbench.paths import benchmark_scene_path
from mogbench.scene.format import load_scene
from mogbench.state import ObjectState


@pytest.fixture(scope="module")
def scene():
    return load_scene(benchmark_scene_path(0))


@pytest.fixture(scope="module")
def world(scene):
    return build_world(scene, "low-friction")


def test_objects_are_prisms_with_their_mass_and_friction(scene, world):
    model, h = world
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    for o in scene.objects:
        b = model.body(f"obj_{o.id}")
        assert b.mass[0] == pytest.approx(o.mass, rel=1e-9)
        g = model.geom(f"obj_{o.id}")
        assert g.friction[0] == pytest.approx(materials.LOW_FRICTION_MU)
        # pads and table outrank the objects, so their pair values are the ones MuJoCo uses
        assert g.priority[0] < model.geom("left_pad").priority[0]
        assert g.priority[0] < model.geom("table_top").priority[0]
        assert model.geom("left_pad").friction[0] == pytest.approx(materials.LOW_FRICTION.pad_object.mu)
        assert model.geom("table_top").friction[0] == pytest.approx(materials.LOW_FRICTION.object_table.mu)
        # the prism stands on the table, as tall as the object, with the object's outline
        mid = model.geom_dataid[g.id]
        local = model.mesh_vert[model.mesh_vertadr[mid] : model.mesh_vertadr[mid] + model.mesh_vertnum[mid]]
        world_v = local @ data.geom_xmat[g.id].reshape(3, 3).T + data.geom_xpos[g.id]
        assert world_v[:, 2].min() == pytest.approx(0.0, abs=1e-6)
        assert world_v[:, 2].max() == pytest.approx(o.height, abs=1e-6)
        top = world_v[world_v[:, 2] > o.height / 2][:, :2]
        d = np.linalg.norm(top[:, None] - o.vertices[None], axis=2)
        assert d.min(axis=0).max() < 1e-6
    assert len(h.object_ids) == len(scene.objects) == 58


def test_solver_options_that_let_friction_decide(world):
    model, _ = world
    opt = model.opt
    assert opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert opt.impratio >= 10
    assert opt.timestep <= 0.002
    assert opt.solver == mujoco.mjtSolver.mjSOL_NEWTON
    assert not opt.disableflags & mujoco.mjtDisableBit.mjDSBL_MULTICCD
    assert opt.enableflags & mujoco.mjtEnableBit.mjENBL_SLEEP


def test_objects_start_asleep_and_at_rest(world):
    model, h = world
    data = mujoco.MjData(model)
    before = data.qpos.copy()
    for _ in range(200):
        mujoco.mj_step(model, data)
    assert data.ntree_awake <= 1  # only the arm
    obj = np.concatenate([np.arange(h.object_qpos[i], h.object_qpos[i] + 7) for i in h.object_ids])
    np.testing.assert_allclose(data.qpos[obj], before[obj], atol=1e-9)


def test_camera_is_the_d435_overhead(world):
    model, _ = world
    cam = model.camera("overhead")
    assert cam.fovy[0] == pytest.approx(D435_OVERHEAD.fovy_deg)
    np.testing.assert_allclose(model.cam_pos[cam.id], D435_OVERHEAD.position)


def test_neighbouring_objects_get_different_colours(scene):
    import shapely

    colours = object_colours(scene.objects)
    assert set(map(tuple, colours.values())) <= set(PALETTE)
    polys = {o.id: shapely.Polygon(o.vertices) for o in scene.objects}
    for a in scene.objects:
        for b in scene.objects:
            if a.id < b.id and polys[a.id].distance(polys[b.id]) < 0.015:
                assert colours[a.id] != colours[b.id], (a.id, b.id)
    assert object_colours(scene.objects) == colours  # deterministic


def test_add_prisms_builds_an_observed_state_into_a_fresh_spec():
    spec = mujoco.MjSpec()
    state = [ObjectState(7, np.array([[0, 0], [0.03, 0], [0.03, 0.02], [0, 0.02]]))]
    names = add_prisms(spec, state, friction=0.3)
    model = spec.compile()
    assert names == {7: "obj_7"}
    assert model.body("obj_7").mass[0] == pytest.approx(0.03 * 0.02 * 0.02 * 1190)
    assert model.geom("obj_7").friction[0] == pytest.approx(0.3)


def test_unknown_object_set_is_a_config_error(scene):
    with pytest.raises(ConfigError, match="unknown object set 'sticky'"):
        build_world(scene, "sticky")


def test_render_overhead_shows_the_objects(scene, world):
    model, _ = world
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    try:
        img = render_overhead(model, data)
    except Exception as e:  # no GL on this machine
        pytest.skip(f"no offscreen GL: {e}")
    assert img.shape == (D435_OVERHEAD.height, D435_OVERHEAD.width, 3) and img.dtype == np.uint8
    # an object centre shows its palette colour, the table light grey
    colours = object_colours(scene.objects)
    o = scene.objects[0]
    u, v = D435_OVERHEAD.world_to_pixel(np.array([[*o.pose[:2], o.height]]))[0]
    px = img[int(round(v)), int(round(u))].astype(float) / 255
    assert np.argmax(px) == np.argmax(colours[o.id][:3])
    assert np.ptp(px) > 0.3  # saturated
    corner = img[5, 5].astype(float) / 255
    assert np.ptp(corner) < 0.05 and corner.mean() > 0.5


@pytest.mark.parametrize("radius", [0.0, 0.0015, 0.004])
def test_rounded_pad_edges_keep_the_pad_and_round_only_its_sides(radius):
    """Rays cast at the left pad's face across the band: flat to within r of each side, then the arc of radius
    r (receding by r - sqrt(r^2 - (|y| - (11 mm - r))^2)), and nothing beyond the 22 mm band."""
    from mogbench.backends.mujoco.world import PAD_EDGE_GEOMS, present
    from mogbench.scene.format import Scene, SceneObject

    square = SceneObject(0, np.array([[0.3, 0.3], [0.33, 0.3], [0.33, 0.33], [0.3, 0.33]]), 0.02, 0.01)
    from dataclasses import replace

    from mogbench.backends.mujoco.materials import DEFAULT_CELL_MATERIALS

    model, h = build_world(Scene((square,)), "frictional", cell=replace(DEFAULT_CELL_MATERIALS, pad_edge_radius_m=radius))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    edges = present(model, PAD_EDGE_GEOMS)
    assert len(edges) == (4 if radius else 0) and set(edges) <= h.gripper_geoms
    pad = model.geom("left_pad").id
    rot, centre = data.geom_xmat[pad].reshape(3, 3), data.geom_xpos[pad]
    face = centre + rot[:, 0] * 0.006  # the left pad's face, facing the jaws' centre along its local +x
    parts = [pad] + [g for g in edges if model.geom(g).name.startswith("left_pad")]

    def ray(start):
        hits = [mujoco.mju_rayGeom(data.geom_xpos[g], data.geom_xmat[g], model.geom_size[g], start, -rot[:, 0],
                                  int(model.geom_type[g])) for g in parts]
        return min((d for d in hits if d >= 0), default=-1.0)

    for y in (0.0, 0.005, 0.0109 - radius, 0.0105, -0.0108, 0.0109):
        inset = abs(y) - (0.011 - radius)
        want = 0.01 + (radius - np.sqrt(radius**2 - inset**2) if inset > 0 else 0.0)
        assert ray(face + rot[:, 0] * 0.01 + rot[:, 1] * y) == pytest.approx(want, abs=2e-6), (radius, y)
    assert ray(face + rot[:, 0] * 0.01 + rot[:, 1] * 0.0111) == -1  # just beyond the band's side: no pad


def test_a_rounded_edge_belongs_to_its_pad():
    from mogbench.backends.mujoco.world import PAD_EDGE_GEOMS, pad_of

    assert [pad_of(n) for n in PAD_EDGE_GEOMS] == ["left_pad", "left_pad", "right_pad", "right_pad"]
    assert pad_of("right_pad") == "right_pad" and pad_of("housing") == "housing" and pad_of("table_top") == "table_top"
