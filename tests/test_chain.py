"""The statics of a vertex-to-face row as a chain of links pinned at its
vertex contacts (``validation.chain``), against closed forms derived by hand."""

import math

import numpy as np
import pytest

from mogbench.errors import ConfigError
from mogbench.scene.objects import ObjectSpec
from mogbench.validation import rows as R
from mogbench.validation.chain import Hinge, admissible_offsets, chain_pins, fold_margin, inclination_deg

FRICTION_TO_SPARE = 1e4
"""So much that the cone leaves each hinge its whole patch at any tangential load the chain needs."""


def pins_on_a_line(l0=0.015, l1=0.015, slope=0.0, links=None):
    u = np.cumsum([0.0, l0, l1] if links is None else [0.0, *links])
    return np.column_stack([u, slope * u])


@pytest.mark.parametrize("l0,l1", [(0.015, 0.015), (0.01, 0.025)])
def test_collinear_links_hold_up_to_the_hinges_moments(l0, l1):
    """Virtual work: moving the middle pin by d shortens the span by
    d^2 (1/l0 + 1/l1) / 2, against hinge turns d/l0, d (1/l0 + 1/l1), d/l1."""
    a = (0.4e-3, 0.5e-3, 1.0e-3)
    hinges = tuple(Hinge(FRICTION_TO_SPARE, x) for x in a)
    s = 1 / l0 + 1 / l1
    d_star = (a[0] / l0 + a[1] * s + a[2] / l1) / s
    lo, hi = admissible_offsets(pins_on_a_line(l0, l1), hinges)
    assert (lo, hi) == (pytest.approx(-d_star, rel=1e-6), pytest.approx(d_star, rel=1e-6))
    if l0 == l1:
        assert d_star == pytest.approx(a[1] + (a[0] + a[2]) / 2)


@pytest.mark.parametrize("n_links,moved", [(3, 1), (3, 2), (4, 1), (4, 2), (4, 3)])
def test_an_inner_hinge_of_a_longer_chain_holds_up_to_two_patches(n_links, moved):
    """Collinear pins, equal patches a, friction to spare: moving hinge j by
    d makes m_j = m_0 + d and every other m_i = m_0 (at q = 0), so it stands
    iff d <= 2a; a tangential load only tilts every link alike and buys
    nothing (its running sums grow with the link count)."""
    a = 0.5e-3
    pins = pins_on_a_line(links=[0.015] * n_links)
    lo, hi = admissible_offsets(pins, (Hinge(FRICTION_TO_SPARE, a),) * (n_links + 1), moved)
    assert (lo, hi) == (pytest.approx(-2 * a, rel=1e-6), pytest.approx(2 * a, rel=1e-6))


def test_knife_edges_allow_only_the_straight_line():
    hinges = (Hinge(1.0, 1e-9),) * 3
    lo, hi = admissible_offsets(pins_on_a_line(), hinges)
    assert abs(lo) < 1e-8 and abs(hi) < 1e-8
    assert fold_margin(pins_on_a_line(), hinges, 1e-4) < 0


@pytest.mark.parametrize("mu,inside", [(0.0905, True), (0.0895, False)])
def test_a_chain_inclined_beyond_the_friction_angle_cannot_stay_straight(mu, inside):
    """Pins on a line at tan 0.09 to the closing axis, nearly knife edges:
    the squeeze along u needs q = 0.09 across every hinge (the moments can
    make up (h0 + h1 - (l0 + l1) q) only up to a0 + a2, here 7e-6 in q)."""
    hinges = (Hinge(mu, 1e-7), Hinge(mu, 1e-7), Hinge(1.0, 1e-7))
    r = admissible_offsets(pins_on_a_line(slope=0.09), hinges)
    assert (r is not None) == inside


def test_hinge_moments_make_up_part_of_an_inclination():
    """Sum of the two balances: |h0 + h1 - (l0 + l1) q| <= a0 + a2, so with
    0.5 and 1 mm patches over 30 mm a chain at tan 0.09 stands with mu = 0.08."""
    hinges = (Hinge(0.08, 0.5e-3), Hinge(0.08, 0.5e-3), Hinge(1.0, 1e-3))
    assert admissible_offsets(pins_on_a_line(slope=0.09), hinges) is not None
    assert admissible_offsets(pins_on_a_line(slope=0.2), hinges) is None


def test_the_elliptic_cone_shares_each_hinge_between_friction_and_moment():
    """Inclined at tan 0.3 with mu 0.5 everywhere, q = 0.3 leaves each hinge
    sqrt(1 - 0.6^2) = 0.8 of its patch (the interval's width is smooth in q,
    so the best q stays 0.3 to first order: the bound is met within 1 %)."""
    a = (0.5e-3, 0.5e-3, 1.0e-3)
    hinges = tuple(Hinge(0.5, x) for x in a)
    lo, hi = admissible_offsets(pins_on_a_line(slope=0.3), hinges)
    flat = a[1] + (a[0] + a[2]) / 2
    # measured across w, the middle pin's offset; the links are longer by 1/cos but equal, so the ratio holds
    assert (hi - lo) / 2 == pytest.approx(0.8 * flat, rel=0.01)
    assert (hi - lo) / 2 < flat


def test_offsets_are_symmetric_for_a_symmetric_chain_and_shift_with_the_middle_pin():
    hinges = (Hinge(0.5, 0.5e-3), Hinge(0.5, 0.5e-3), Hinge(1.0, 1e-3))
    p = pins_on_a_line()
    lo, hi = admissible_offsets(p, hinges)
    assert lo == pytest.approx(-hi, rel=1e-6)
    moved = p.copy()
    moved[1, 1] += 0.3e-3
    lo2, hi2 = admissible_offsets(moved, hinges)
    assert (lo2, hi2) == (pytest.approx(lo - 0.3e-3, abs=1e-9), pytest.approx(hi - 0.3e-3, abs=1e-9))


def test_bad_chains_are_refused():
    hinges = (Hinge(0.5, 0.5e-3),) * 3
    with pytest.raises(ConfigError, match="2 or more finite pins"):
        admissible_offsets(np.zeros((1, 2)), hinges[:1])
    with pytest.raises(ConfigError, match="one hinge .* per pin"):
        admissible_offsets(pins_on_a_line(), hinges[:2])
    with pytest.raises(ConfigError, match="pin 3 to move"):
        admissible_offsets(pins_on_a_line(), hinges, 3)
    with pytest.raises(ConfigError, match="follow each other along u"):
        admissible_offsets(pins_on_a_line()[::-1], hinges)
    with pytest.raises(ConfigError, match="mu > 0"):
        admissible_offsets(pins_on_a_line(), (Hinge(0.0, 1e-3),) * 3)


def pentagon(r=0.012):
    a = np.linspace(0, 2 * np.pi, 6)[:-1] + 0.1
    return np.column_stack([r * np.cos(a), r * np.sin(a)]) * [1.0, 0.8]


@pytest.mark.parametrize("k", [2, 3, 4])
def test_pins_of_a_drawn_vertex_to_face_row_are_its_contacts_and_the_pad_end(k):
    lay = R.identical_row(ObjectSpec(0, pentagon(), 0.02, 0.01), "vertex-to-face", k)
    polys = R.place(lay, [0.0] * (k - 1))
    pins = chain_pins(polys)
    assert len(pins) == k
    for i in range(k - 1):
        assert pins[i] == pytest.approx(R.contact(polys[i], polys[i + 1]).point)
    assert pins[-1][0] == pytest.approx(polys[-1][:, 0].max())
    # an exactly drawn row puts its vertices on one line
    assert fold_margin(pins, (Hinge(0.5, 0.0),) * k) == pytest.approx(0.0, abs=1e-9)
    assert math.isfinite(inclination_deg(pins))


def test_a_face_to_face_row_is_not_a_chain_of_hinges():
    sq = np.array([[-0.01, -0.01], [0.01, -0.01], [0.01, 0.01], [-0.01, 0.01]])
    lay = R.identical_row(ObjectSpec(0, sq, 0.02, 0.01), "face-to-face", 3)
    with pytest.raises(ConfigError, match="vertex-to-face contacts only"):
        chain_pins(R.place(lay, [0.0, 0.0]))
