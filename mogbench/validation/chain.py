"""A vertex-to-face row as a chain of links pinned at vertex contacts, and
the statics that say whether it can stay straight under the squeeze.

The row is pad | P0 > P1 > ... > P(k-1) > pad (``rows.vertex_to_face``): the
first prism's face lies on the left pad, which holds it; each prism's vertex
presses on the next one's face, and the last one's on the right pad. So the
prisms after the first are k - 1 rigid links pinned at k vertex contacts
("hinges") p0 .. p(k-1), each contact's normal along the closing axis u (the
faces of an exactly drawn row are square to it). Each hinge carries the
squeeze P along u, a tangential force Q across it (the same at every hinge:
the links have no other lateral load; their weight and the table's
friction, under 0.3 N against P >= 20 N, are left out) and a moment M_i about
the vertical edge. With d_i = p_{i+1} - p_i = (l_i, h_i), the moment balance
of link i (between hinges i and i + 1), divided by P (q = Q / P and
m_i = M_i / P, a length, each m_i taken as the moment on the link after
hinge i), is

    m_{i+1} = m_i + h_i - l_i q

and each hinge holds its share inside MuJoCo's elliptic cone of that contact
(docs/mujoco.md, "What MuJoCo's cone does to the edge model"):
(q / mu_i)^2 + (m_i / a_i)^2 <= 1, with mu_i the pair's sliding friction and
a_i its edge patch (the rolling coefficient, the most moment per newton the
edge carries). So every m_i is m_0 plus the running sum S_i of (h_j - l_j q),
and the row can stay straight iff some q and m_0 put every m_i inside its
bound (it is statically admissible); if none does, it folds. Two limits of a
row of three (two links) it contains:

- collinear pins, equal links, friction to spare: the middle pin may stand
  off the line of the outer two by at most a1 + (a0 + a2) / 2;
- a chain inclined to u cannot stay straight at any offset once the
  inclination's tangent exceeds mu by more than the outer hinges' moments
  make up, (a0 + a2) / (l0 + l1): a squeeze along u needs that tangential
  load across every hinge.

Every constraint is convex in (q, m_0, the offsets), so the slack is concave
in q and, maximised over q, concave in a pin's offset: both searches below
are golden sections on unimodal functions.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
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


def _slack(q: float, d: np.ndarray, hinges: Sequence[Hinge]) -> float:
    """Width of the interval of first-hinge moments m_0 that keeps every
    hinge inside its cone at tangential load q; negative: none does."""
    lo, hi, s = -math.inf, math.inf, 0.0
    for i, h in enumerate(hinges):
        r = h.patch_m * math.sqrt(max(0.0, 1.0 - (q / h.mu) ** 2))
        lo, hi = max(lo, -r - s), min(hi, r - s)
        if i < len(d):
            s += float(d[i, 1]) - float(d[i, 0]) * q
    return hi - lo


def _check(pins: np.ndarray, hinges: Sequence[Hinge], moved: int) -> np.ndarray:
    p = np.asarray(pins, float)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 2 or not np.isfinite(p).all():
        raise ConfigError(f"a chain needs 2 or more finite pins (u, w), got shape {p.shape}")
    if len(hinges) != len(p) or any(not (h.mu > 0 and h.patch_m >= 0) for h in hinges):
        raise ConfigError(f"one hinge with mu > 0 and patch >= 0 per pin needed, got {len(hinges)} for {len(p)} pins")
    if not (np.diff(p[:, 0]) > 0).all():
        raise ConfigError(f"the pins must follow each other along u, got u = {p[:, 0].tolist()}")
    if not 0 <= moved < len(p):
        raise ConfigError(f"pin {moved} to move: the chain has pins 0..{len(p) - 1}")
    return p


def fold_margin(pins: np.ndarray, hinges: Sequence[Hinge], offset_m: float = 0.0, moved: int | None = None) -> float:
    """How much room [m] the straight chain has, with pin ``moved`` (default:
    the middle one) moved ``offset_m`` along w: the widest interval of
    admissible first-hinge moments over the tangential loads the hinges
    allow. >= 0: it can stay straight."""
    moved = len(pins) // 2 if moved is None else moved
    p = _check(pins, hinges, moved).copy()
    p[moved, 1] += offset_m
    d = np.diff(p, axis=0)
    q_max = min(h.mu for h in hinges)
    return _golden_max(lambda q: _slack(q, d, hinges), -q_max, q_max)[1]


def admissible_offsets(pins: np.ndarray, hinges: Sequence[Hinge],
                       moved: int | None = None) -> tuple[float, float] | None:
    """The offsets [m] of pin ``moved`` (default: the middle one) along w,
    from where it is drawn, at which the chain can stay straight, or None if
    it cannot at any."""
    moved = len(pins) // 2 if moved is None else moved
    p = _check(pins, hinges, moved)
    d = np.abs(np.diff(p, axis=0))
    q_max = min(h.mu for h in hinges)
    # no admissible offset lies beyond this: every |m_i| <= a_i and |q| <= q_max in the balances
    bound = float(d[:, 1].sum() + d[:, 0].sum() * q_max + sum(h.patch_m for h in hinges)) + 1e-6
    best, m = _golden_max(lambda x: fold_margin(p, hinges, x, moved), -bound, bound)
    if m < 0:
        return None

    def edge(outside: float) -> float:
        inside = best
        for _ in range(SEARCH_STEPS):
            mid = (inside + outside) / 2
            if fold_margin(p, hinges, mid, moved) >= 0:
                inside = mid
            else:
                outside = mid
        return inside

    return edge(-bound), edge(bound)


def chain_pins(polys: list[np.ndarray]) -> np.ndarray:
    """The hinges of a vertex-to-face row drawn touching: each prism's vertex
    on the next one's face, and the last prism's extreme point along u where
    the right pad meets it."""
    if len(polys) < 2:
        raise ConfigError(f"a chain is a row of two or more prisms, got {len(polys)}")
    kinds = [c.kind if c is not None else None for c in contacts(polys)]
    if kinds != ["vertex-to-face"] * (len(polys) - 1):
        raise ConfigError(f"a chain of links needs vertex-to-face contacts only, the row has {kinds}")
    pts = contact_points(polys)
    return np.vstack([pts[: len(polys) - 1], pts[-1:]])


def inclination_deg(pins: np.ndarray) -> float:
    """Angle of the line through the outer pins to the closing axis."""
    d = np.asarray(pins, float)[-1] - np.asarray(pins, float)[0]
    return math.degrees(math.atan2(d[1], d[0]))
