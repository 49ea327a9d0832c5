"""Polygon extraction: a region's boundary pixels -> its convex polygon, with
the right number of vertices, to sub-pixel accuracy (paper Sec. VI: "using
their convex hulls to find vertices").

The convex hull of a digitised polygon has many spurious vertices along
slanted edges. They are removed one at a time, always the one whose removal
moves the outline least, until removing any other would move it more than
``merge_tol_px`` (the object set's sharpest corner, 12.5 deg between 10 mm
edges, moves it ~1 px). Each edge is then re-fitted by least squares to the
boundary pixels it explains and the vertices are the intersections of
consecutive edges.

Boundary pixels are pixel centres, inside the true edge by half a pixel's
extent across it on average; the fitted lines are shifted out by that bias.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class PolygonFitConfig:
    merge_tol_px: float = 0.5
    max_vertices: int = 8
    """N_v of the paper: the most vertices an object has."""
    min_turn_deg: float = 5.0
    """A fitted corner turning less than this is a straight edge."""
    min_edge_px: float = 3.0
    """Fitted edges shorter than this are chamfers of the digitised hull at a
    sharp corner (the object set's shortest edge is 4.4 mm, ~4 px)."""
    merge_rms_px: float = 0.18
    """Two edges whose points fit one line this well are one edge (a straight
    edge's sub-pixel boundary ripples by ~0.1 px; the sharpest real corner
    leaves >= 0.3 px)."""
    edge_trim_px: float = 1.5
    """Boundary pixels this close to a corner are left out of the line fits."""


def _hull_indices(points: np.ndarray) -> np.ndarray:
    """Indices of the convex hull vertices, in contour order."""
    idx = cv2.convexHull(points.reshape(-1, 1, 2).astype(np.float32), returnPoints=False).ravel()
    return np.sort(idx)


def _removal_cost(hull: np.ndarray, keep: list[int], i: int) -> float:
    """How far the outline moves if kept vertex i goes: the largest distance
    of the hull vertices it spans to the chord that replaces it."""
    k, n = len(keep), len(hull)
    a, b = keep[i - 1], keep[(i + 1) % k]
    span = np.arange(a + 1, b + (n if b <= a else 0)) % n
    d = hull[b] - hull[a]
    nd = float(np.hypot(d[0], d[1]))
    if nd < 1e-9 or not len(span):
        return 0.0
    q = hull[span] - hull[a]
    return float(np.abs(q[:, 0] * d[1] - q[:, 1] * d[0]).max()) / nd


def _decimate(hull: np.ndarray, tol: float, max_vertices: int) -> list[int]:
    keep = list(range(len(hull)))
    costs = [_removal_cost(hull, keep, i) for i in range(len(keep))]
    while len(keep) > 3:
        i = int(np.argmin(costs))
        if costs[i] > tol and len(keep) <= max_vertices:
            break
        del keep[i], costs[i]
        k = len(keep)
        for j in ((i - 1) % k, i % k):
            costs[j] = _removal_cost(hull, keep, j)
    return keep


def _fit_lines(points: np.ndarray, corners: np.ndarray, trim: float, orientation: float, sample_px: float) -> np.ndarray:
    """(k, 3) lines a x + b y = c, (a, b) the outward unit normal, one per edge
    corners[i] -> corners[i+1], refit to the boundary points nearest to it."""
    k = len(corners)
    starts, ends = corners, np.roll(corners, -1, axis=0)
    d = ends - starts
    length = np.linalg.norm(d, axis=1)
    u = d / length[:, None]
    # Outward normal: right of the direction of travel when the shoelace area is positive.
    normal = np.stack([u[:, 1], -u[:, 0]], axis=1) * (1.0 if orientation > 0 else -1.0)
    rel = points[:, None, :] - starts[None, :, :]
    t = (rel * u[None]).sum(axis=2)
    off = (rel * normal[None]).sum(axis=2)
    dist = np.where((t >= 0) & (t <= length[None]), np.abs(off), np.inf)
    owner = np.argmin(dist, axis=1)
    lines = np.empty((k, 3))
    for i in range(k):
        sel = (owner == i) & (t[:, i] >= trim) & (t[:, i] <= length[i] - trim) & np.isfinite(dist[:, i])
        p = points[sel]
        n = normal[i]
        if len(p) >= 3:
            c = p.mean(axis=0)
            _, _, vt = np.linalg.svd(p - c, full_matrices=False)
            n_fit = np.array([vt[1, 0], vt[1, 1]])
            n = n_fit if n_fit @ normal[i] > 0 else -n_fit
            if n @ normal[i] < np.cos(np.radians(20)):
                n, c = normal[i], starts[i]
        else:
            c = starts[i]
        bias = 0.5 * sample_px * max(abs(n[0]), abs(n[1]))
        lines[i] = [n[0], n[1], n @ c + bias]
    return lines


def _intersect(lines: np.ndarray) -> np.ndarray | None:
    k = len(lines)
    out = np.empty((k, 2))
    for i in range(k):
        a = np.array([lines[i - 1, :2], lines[i, :2]])
        det = np.linalg.det(a)
        if abs(det) < 1e-6:
            return None
        out[i] = np.linalg.solve(a, np.array([lines[i - 1, 2], lines[i, 2]]))
    return out


def _turns_deg(v: np.ndarray) -> np.ndarray:
    e = np.roll(v, -1, axis=0) - v
    ang = np.arctan2(e[:, 1], e[:, 0])
    turn = (ang - np.roll(ang, 1) + np.pi) % (2 * np.pi) - np.pi
    return np.degrees(np.abs(turn))


def fit_polygon(contour: np.ndarray, sample_px: float = 1.0, config: PolygonFitConfig = PolygonFitConfig()) -> np.ndarray:
    """(m, 2) boundary points (u, v), traced on a grid of spacing
    ``sample_px`` -> (k, 2) polygon vertices in continuous pixel coordinates."""
    points = contour.reshape(-1, 2).astype(float)
    hull = points[_hull_indices(points)]
    # Cheap first pass: Douglas-Peucker keeps every vertex the greedy pass could want.
    if len(hull) > 12:
        dp = cv2.approxPolyDP(hull.reshape(-1, 1, 2).astype(np.float32), 0.3 * config.merge_tol_px, True).reshape(-1, 2)
        hull = dp.astype(float)
    keep = _decimate(hull, config.merge_tol_px, config.max_vertices)
    corners = hull[keep]
    x, y = corners[:, 0], corners[:, 1]
    orientation = float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
    lines = _fit_lines(points, corners, config.edge_trim_px, orientation, sample_px)
    while True:
        verts = _intersect(lines)
        if verts is None or np.abs(verts - _nearest(verts, corners)).max() > 4.0:
            verts = corners  # degenerate refit: keep the hull corners
            lines = _fit_lines(points, corners, 0.0, orientation, sample_px)
        if len(verts) <= 3:
            return verts
        # A digitised corner is cut off by a short chamfer edge of the hull:
        # drop the edge and let its neighbours meet.
        edge_len = np.linalg.norm(np.roll(verts, -1, axis=0) - verts, axis=1)
        turns = _turns_deg(verts)
        if edge_len.min() < config.min_edge_px:
            lines = np.delete(lines, int(np.argmin(edge_len)), axis=0)
            corners = _intersect(lines) if _intersect(lines) is not None else np.delete(corners, int(np.argmin(edge_len)), axis=0)
        elif turns.min() < config.min_turn_deg:
            corners = np.delete(verts, int(np.argmin(turns)), axis=0)
            lines = _fit_lines(points, corners, config.edge_trim_px, orientation, sample_px)
        else:
            rms = _merged_rms(points, verts, config.edge_trim_px)
            if rms.min() >= config.merge_rms_px:
                return verts
            corners = np.delete(verts, int(np.argmin(rms)), axis=0)
            lines = _fit_lines(points, corners, config.edge_trim_px, orientation, sample_px)


def _merged_rms(points: np.ndarray, verts: np.ndarray, trim: float) -> np.ndarray:
    """For each vertex, the RMS distance of the boundary points of its two
    edges to the single line that fits them best: small when the vertex is a
    ripple on a straight edge rather than a corner."""
    k = len(verts)
    out = np.full(k, np.inf)
    for i in range(k):
        a, b = verts[i - 1], verts[(i + 1) % k]
        d = b - a
        length = np.linalg.norm(d)
        if length < 2 * trim + 1e-9:
            continue
        u = d / length
        rel = points - a
        t = rel @ u
        off = rel @ np.array([-u[1], u[0]])
        # Points of the two edges: within the chord's span and near the path a -> v -> b.
        v = verts[i]
        reach = abs((v - a) @ np.array([-u[1], u[0]])) + 1.0
        sel = (t >= trim) & (t <= length - trim) & (np.abs(off) <= reach)
        p = points[sel]
        if len(p) < 6:
            continue
        c = p - p.mean(axis=0)
        out[i] = float(np.linalg.svd(c, compute_uv=False)[-1] / np.sqrt(len(p)))
    return out


def _nearest(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """For each point of a, the nearest point of b."""
    return b[np.argmin(np.linalg.norm(a[:, None] - b[None], axis=2), axis=1)]
