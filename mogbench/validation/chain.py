"""A vertex-to-face row of three as a chain of two links pinned at vertex
contacts, and the statics that say whether it can stay straight under the
squeeze.

The row is pad | A > B > C > pad (``rows.vertex_to_face``): A's face lies on
the left pad, which holds it; A's vertex presses on B's face, B's on C's face
and C's on the right pad. So B and C are two rigid links pinned at three
vertex contacts ("hinges") p0, p1, p2, each contact's normal along the
closing axis u (the faces of an exactly drawn row are square to it). Each
hinge carries the squeeze P along u, a tangential force Q across it (the
same at all three: B and C have no other lateral load; their weight and the
table's friction, under 0.3 N against P >= 20 N, are left out) and a moment
M_i about the vertical edge. With d_i = p_{i+1} - p_i = (l_i, h_i), the
moment balances of B and of C about p1, divided by P (q = Q / P,
m_i = M_i / P, a length), are

    h0 - l0 q + m0 - m1 = 0
    h1 - l1 q + m1 + m2 = 0

and each hinge holds its share inside MuJoCo's elliptic cone of that contact
(docs/mujoco.md, "What MuJoCo's cone does to the edge model"):
(q / mu_i)^2 + (m_i / a_i)^2 <= 1, with mu_i the pair's sliding friction and
a_i its edge patch (the rolling coefficient, the most moment per newton the
edge carries). The row can stay straight iff some (q, m0, m1, m2) satisfies
all of it (it is statically admissible); if none does, it folds. Two limits
it contains:

- collinear pins, equal links, friction to spare: the middle pin may stand
  off the line of the outer two by at most a1 + (a0 + a2) / 2;
- a chain inclined to u cannot stay straight at any offset once the
  inclination's tangent exceeds mu by more than the outer hinges' moments
  make up, (a0 + a2) / (l0 + l1) (the sum of the two balances): a squeeze
  along u needs that tangential load across every hinge.

Every constraint is convex in (q, m1, offset), so the slack is concave in q
and, maximised over q, concave in the middle pin's offset: both searches
below are golden sections on unimodal functions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mogbench.errors import ConfigError

from .rows import contact_points, contacts

GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0
SEARCH_STEPS = 80
"""Golden-section steps: the bracket shrinks by 0.618^80 ~ 1e-17 of its width."""


@dataclass(frozen=True)
class Hinge:
    """A vertex contact as a pin: its pair's sliding friction and edge patch [m]."""

    mu: float
    patch_m: float


def _golden_max(f, lo: float, hi: float) -> tuple[float, float]:
    """(x, f(x)) at the maximum of a unimodal f on [lo, hi]."""
    a, b = lo, hi
    c, d = b - GOLDEN * (b - a), a + GOLDEN * (b - a)
    fc, fd = f(c), f(d)
    for _ in range(SEARCH_STEPS):
        if fc >= fd:
            b, d, fd = d, c, fc
            c = b - GOLDEN * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + GOLDEN * (b - a)
            fd = f(d)
    x = (a + b) / 2
    return x, f(x)


def _slack(q: float, h0: float, h1: float, l0: float, l1: float, hinges: tuple[Hinge, Hinge, Hinge]) -> float:
    """Width of the interval of middle-hinge moments m1 that keeps all three
    hinges inside their cones at tangential load q; negative: none does."""
    r = [h.patch_m * math.sqrt(max(0.0, 1.0 - (q / h.mu) ** 2)) for h in hinges]
    lo = max(-r[1], h0 - l0 * q - r[0], -h1 + l1 * q - r[2])
    hi = min(r[1], h0 - l0 * q + r[0], -h1 + l1 * q + r[2])
    return hi - lo


def _check(pins: np.ndarray, hinges: tuple[Hinge, Hinge, Hinge]) -> np.ndarray:
    p = np.asarray(pins, float)
    if p.shape != (3, 2) or not np.isfinite(p).all():
        raise ConfigError(f"a two-link chain needs 3 finite pins (u, w), got shape {p.shape}")
    if len(hinges) != 3 or any(not (h.mu > 0 and h.patch_m >= 0) for h in hinges):
        raise ConfigError(f"three hinges with mu > 0 and patch >= 0 needed, got {hinges}")
    if not (p[1, 0] > p[0, 0] and p[2, 0] > p[1, 0]):
        raise ConfigError(f"the pins must follow each other along u, got u = {p[:, 0].tolist()}")
    return p


def fold_margin(pins: np.ndarray, hinges: tuple[Hinge, Hinge, Hinge], offset_m: float = 0.0) -> float:
    """How much room [m] the straight chain has, with its middle pin moved
    ``offset_m`` along w: the widest interval of admissible middle moments
    over the tangential loads the hinges allow. >= 0: it can stay straight."""
    p = _check(pins, hinges)
    (l0, h0), (l1, h1) = np.diff(p, axis=0)
    h0, h1 = float(h0) + offset_m, float(h1) - offset_m
    q_max = min(h.mu for h in hinges)
    return _golden_max(lambda q: _slack(q, h0, h1, float(l0), float(l1), hinges), -q_max, q_max)[1]


def admissible_offsets(pins: np.ndarray, hinges: tuple[Hinge, Hinge, Hinge]) -> tuple[float, float] | None:
    """The offsets [m] of the middle pin along w (from where it is drawn) at
    which the chain can stay straight, or None if it cannot at any."""
    p = _check(pins, hinges)
    (l0, h0), (l1, h1) = np.abs(np.diff(p, axis=0))
    q_max = min(h.mu for h in hinges)
    # no admissible offset lies beyond this: |m_i| <= a_i and |q| <= q_max in the first balance
    bound = float(h0 + h1 + (l0 + l1) * q_max + sum(h.patch_m for h in hinges)) + 1e-6
    best, m = _golden_max(lambda x: fold_margin(p, hinges, x), -bound, bound)
    if m < 0:
        return None

    def edge(outside: float) -> float:
        inside = best
        for _ in range(SEARCH_STEPS):
            mid = (inside + outside) / 2
            if fold_margin(p, hinges, mid) >= 0:
                inside = mid
            else:
                outside = mid
        return inside

    return edge(-bound), edge(bound)


def toggle_pins(polys: list[np.ndarray]) -> np.ndarray:
    """The three hinges of a vertex-to-face row of three drawn touching: A's
    vertex on B's face, B's on C's face, and C's extreme point along u where
    the right pad meets it."""
    if len(polys) != 3:
        raise ConfigError(f"a two-link chain is a row of three prisms, got {len(polys)}")
    kinds = [c.kind if c is not None else None for c in contacts(polys)]
    if kinds != ["vertex-to-face", "vertex-to-face"]:
        raise ConfigError(f"a two-link chain needs two vertex-to-face contacts, the row has {kinds}")
    pts = contact_points(polys)
    return np.array([pts[0], pts[1], pts[3]])


def inclination_deg(pins: np.ndarray) -> float:
    """Angle of the line through the outer pins to the closing axis."""
    d = np.asarray(pins, float)[2] - np.asarray(pins, float)[0]
    return math.degrees(math.atan2(d[1], d[0]))
