import numpy as np

from mogbench.backends.mujoco.outcome import ObjectPlacement, classify, reachable_area
from mogbench.backends.mujoco.world import BOX_CENTRE, WorldHandles
from mogbench.scene.format import DEFAULT_WORKSPACE

AREA = reachable_area(DEFAULT_WORKSPACE)


def handles(n):
    ids = tuple(range(n))
    z = np.zeros(0, int)
    return WorldHandles(ids, {}, {}, {}, {i: 0.02 for i in ids}, {}, True, z, z, z, z, z, -1, frozenset(), -1, -1, -1)


def test_classify_reads_box_push_topple_and_fall_from_poses():
    up = np.array([1.0, 0, 0, 0])
    tipped = np.array([np.cos(np.pi / 4), np.sin(np.pi / 4), 0, 0])  # 90 deg about x
    before = ObjectPlacement(np.array([[0, 0, 0.01], [0.1, 0, 0.01], [0.2, 0, 0.01], [0.3, 0, 0.01], [-0.1, 0, 0.01]]), np.tile(up, (5, 1)))
    after = ObjectPlacement(
        np.array([[*BOX_CENTRE, 0.015], [0.11, 0, 0.01], [0.2, 0, 0.015], [0.3, 0, -0.5], [-0.1, 0.002, 0.01]]),
        np.array([up, up, tipped, up, up]),
    )
    c = classify(before, after, handles(5), AREA)
    assert c.in_box == (0,)
    assert c.pushed == (1,)  # 10 mm; object 4 moved only 2 mm
    assert c.toppled == (2,)
    assert c.left_table == (3,)
    assert c.on_table == (1, 2, 4)
    # already in the box before: not counted again
    assert classify(after, after, handles(5), AREA).in_box == ()


def test_object_pushed_out_of_reach_has_left_the_table():
    up = np.tile(np.array([1.0, 0, 0, 0]), (2, 1))
    before = ObjectPlacement(np.array([[0.29, 0, 0.01], [0.0, 0.2, 0.01]]), up)
    # Object 0 slides 5 cm beyond the workspace edge, past the 3 cm margin; object 1 by 2 cm, within it.
    after = ObjectPlacement(np.array([[0.35, 0, 0.01], [0.0, 0.24, 0.01]]), up)
    c = classify(before, after, handles(2), AREA)
    assert c.left_table == (0,)
    assert c.on_table == (1,)
