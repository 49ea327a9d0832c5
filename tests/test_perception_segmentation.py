import cv2
import numpy as np
import pytest

from mogbench.camera import D435_OVERHEAD
from mogbench.errors import PerceptionError
from mogbench.perception.matching import match_to_truth
from mogbench.perception.recover import recover_state
from mogbench.perception.segmentation import SegmentationConfig, hue_peaks, segment_objects, split_touching
from mogbench.perception.synthetic import palette, render_synthetic
from mogbench.state import ObjectState, State

H = 0.02
RED = palette()[0]
BLUE = palette()[6]


def _touching_pair(offset=(0.0, 0.0)):
    # A square and a triangle sharing part of an edge (x = 0.02), as in a cluster.
    a = np.array([[-0.01, -0.012], [0.02, -0.012], [0.02, 0.015], [-0.01, 0.015]]) + offset
    b = np.array([[0.02, -0.005], [0.045, 0.004], [0.02, 0.022]]) + offset
    return State((ObjectState(0, a), ObjectState(1, b)))


SAME_COLOUR_KNOWN_BUG = pytest.mark.xfail(
    strict=True, reason="known bug: the cut piece's polygon fit is non-convex and is dropped (see docs/perception.md)"
)


@pytest.mark.parametrize(
    "colours", [(RED, BLUE), pytest.param((RED, RED), marks=SAME_COLOUR_KNOWN_BUG)], ids=["two-colours", "same-colour"]
)
def test_touching_objects_come_out_separate(colours):
    truth = _touching_pair()
    img = render_synthetic(truth, H, D435_OVERHEAD, colours=colours, noise_std=2.0, random_state=np.random.default_rng(0))
    rec = recover_state(img, D435_OVERHEAD, H)
    m = match_to_truth(rec, truth)
    assert len(rec) == 2 and m.recovered_fraction == 1.0
    assert m.mean_vertex_error_m < 1e-3


def test_side_walls_near_image_edge_are_not_top_face():
    # At x = 0.4 m the outward wall of a 20 mm prism shows ~8 mm beside its top.
    sq = np.array([[0.0, 0.0], [0.03, 0.0], [0.03, 0.03], [0.0, 0.03]]) + [0.40, 0.15]
    truth = State((ObjectState(0, sq),))
    base = D435_OVERHEAD.world_to_pixel(np.column_stack([sq, np.zeros(4)]))
    top = D435_OVERHEAD.world_to_pixel(np.column_stack([sq, np.full(4, H)]))
    assert np.abs(base - top).max() > 7.0  # the wall really is visible
    img = render_synthetic(truth, H, D435_OVERHEAD, colours=[RED])
    m = match_to_truth(recover_state(img, D435_OVERHEAD, H), truth)
    assert m.recovered_fraction == 1.0 and m.mean_vertex_error_m < 0.5e-3


def test_hue_peaks_find_each_palette_colour_once():
    hues = np.concatenate([np.full(500, h) for h in (0, 25, 51, 200)] + [np.arange(256)])  # plus a flat floor
    assert hue_peaks(hues, 80, 8).tolist() == [0, 25, 51, 200]


def test_empty_table_gives_no_objects_and_bad_images_are_refused():
    img = render_synthetic(State(()), H, D435_OVERHEAD)
    assert segment_objects(img) == []
    with pytest.raises(PerceptionError):
        segment_objects(img[:, :, 0])
    with pytest.raises(PerceptionError):
        segment_objects(img.astype(np.float32))
    with pytest.raises(PerceptionError):
        recover_state(img[:100], D435_OVERHEAD, H)


# The top-face mask of benchmark scene 2's object 10 (a lone trapezoid) as the
# MuJoCo render segmented it: wall-fringe pixels classed as top face hang off
# its upper left corner, touching it diagonally.
LONE_FACE_WITH_FRINGE = [
    ".......................................",
    ".............#########################.",
    "...........##.########################.",
    "..........#..#########################.",
    ".............#########################.",
    "............#########################..",
    "...........##########################..",
    "..........###########################..",
    ".........############################..",
    ".........############################..",
    "........#############################..",
    ".......##############################..",
    "......###############################..",
    ".....################################..",
    ".....################################..",
    "....#################################..",
    "...##################################..",
    "..###################################..",
    ".####################################..",
    ".....################################..",
    "...................##################..",
    "................................#####..",
    "...................................#...",
    ".......................................",
]


def _mask(rows: list[str]) -> np.ndarray:
    return np.array([[c == "#" for c in r] for r in rows], np.uint8)


def test_fringe_pixels_do_not_split_a_lone_face():
    # Before the notch search ignored spurs narrower than 3 px this face was cut in two
    # (229 + 337 px), and perception reported 59 objects on a 58-object table.
    mask = _mask(LONE_FACE_WITH_FRINGE)
    pieces = split_touching(mask, SegmentationConfig())
    assert len(pieces) == 1 and int(pieces[0].sum()) == int(mask.sum())


def test_two_touching_faces_in_one_mask_are_still_cut_apart():
    # The same face with a second convex face pressed against its right edge: a real notch.
    face = np.pad(_mask(LONE_FACE_WITH_FRINGE), ((0, 0), (0, 30)))
    other = np.zeros_like(face)
    cv2.fillPoly(other, [np.array([[37, 4], [62, 8], [58, 20], [37, 16]], np.int32)], 1)
    pieces = split_touching(face | other, SegmentationConfig())
    assert len(pieces) == 2
    assert sorted(int(p.sum()) for p in pieces)[0] > 200  # the smaller piece is the second face, not a crumb
