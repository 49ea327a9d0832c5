"""Object identity across camera images (backends/real/tracking.py)."""

import numpy as np

from mogbench.backends.real.tracking import track
from mogbench.state import ObjectState, State


def regular(n: int, area: float, centre) -> np.ndarray:
    ang = np.arange(n) * 2 * np.pi / n
    r = np.sqrt(2 * area / (n * np.sin(2 * np.pi / n)))
    return np.asarray(centre) + r * np.stack([np.cos(ang), np.sin(ang)], axis=1)


def state(*objs) -> State:
    return State(tuple(ObjectState(i, v) for i, v in objs))


def test_unmoved_objects_keep_their_ids_and_a_picked_one_vanishes():
    prev = state((3, regular(4, 9e-4, (0, 0))), (7, regular(6, 8e-4, (0.1, 0))))
    new = state((0, regular(4, 9e-4, (0.001, 0))))
    t = track(prev, new, next_id=1000)
    assert t.state.ids == (3,) and t.vanished == (7,) and t.appeared == ()
    assert abs(t.moved_m[3] - 0.001) < 1e-9


def test_an_object_moved_beyond_the_gate_is_new():
    prev = state((3, regular(4, 9e-4, (0, 0))))
    t = track(prev, state((0, regular(4, 9e-4, (0.05, 0)))), next_id=1000)
    assert t.state.ids == (1000,) and t.vanished == (3,) and t.appeared == (1000,)


def test_a_triangle_is_not_taken_for_the_octagon_it_landed_beside():
    # Similar areas (ratio 1.24): only the shape tells them apart.
    octagon, triangle = regular(8, 9.4e-4, (0, 0)), regular(3, 7.6e-4, (0.03, 0.0))
    prev = state((54, octagon), (8, triangle))
    # The octagon was pushed away (beyond the gate); the triangle slid to 1 cm from the octagon's place.
    new = state((0, regular(8, 9.4e-4, (0.0, 0.08))), (1, regular(3, 7.6e-4, (0.01, 0.0))))
    t = track(prev, new, next_id=1000)
    ids = dict(zip(t.state.ids, [o.vertices.shape[0] for o in t.state.objects]))
    assert ids.get(8) == 3  # the triangle kept its own id
    assert 54 not in ids and t.vanished == (54,)
