"""GenGraspCands of Alg. 2: N_p centres covering the group's convex hull
uniformly, N_theta closing-axis orientations at each, minus every candidate
whose open jaws would land on an object (in the group or not)."""

from __future__ import annotations

import numpy as np
import shapely

from mogbench.geometry.jaws import jaw_collisions
from mogbench.geometry.polygon import pad_vertices
from mogbench.gripper import GripperSpec
from mogbench.jit import kernel
from mogbench.scene.format import Workspace
from mogbench.state import State

N_V_MAX = 8
"""N_v: the most vertices an object of the set has (paper Sec. VII-A (iv))."""


def hull_cover_points(hull: np.ndarray, n_points: int) -> np.ndarray:
    """``n_points`` points spread uniformly over a convex polygon.

    A fine grid inside the hull is thinned by farthest-point sampling from the
    point nearest the centroid: deterministic, and evenly spaced over the
    hull's area rather than its bounding box."""
    poly = shapely.Polygon(hull)
    if poly.area <= 0:
        return np.repeat(hull.mean(axis=0)[None], n_points, axis=0)
    lo, hi = hull.min(axis=0), hull.max(axis=0)
    step = np.sqrt(poly.area / (16 * n_points))
    gx = np.arange(lo[0] + step / 2, hi[0], step)
    gy = np.arange(lo[1] + step / 2, hi[1], step)
    grid = np.stack(np.meshgrid(gx, gy), axis=-1).reshape(-1, 2)
    grid = grid[shapely.contains_xy(poly, grid[:, 0], grid[:, 1])]
    if len(grid) < n_points:
        grid = np.vstack([grid, hull, [np.asarray(poly.centroid.coords[0])]])
    centroid = np.asarray(poly.centroid.coords[0])
    first = int(np.argmin(np.linalg.norm(grid - centroid, axis=1)))
    return grid[farthest_point_sampling(np.ascontiguousarray(grid), first, n_points)]


@kernel("int64[::1](float64[:, ::1], int64, int64)")
def farthest_point_sampling(points: np.ndarray, first: int, n: int) -> np.ndarray:
    """Indices of ``n`` of ``points`` (P, 2): ``first``, then repeatedly the
    point farthest from those chosen (the first of equals)."""
    chosen = np.empty(n, dtype=np.int64)
    chosen[0] = first
    d = np.empty(len(points))
    for i in range(len(points)):
        dx, dy = points[i, 0] - points[first, 0], points[i, 1] - points[first, 1]
        d[i] = np.sqrt(dx * dx + dy * dy)
    for c in range(1, n):
        k = int(np.argmax(d))
        chosen[c] = k
        for i in range(len(points)):
            dx, dy = points[i, 0] - points[k, 0], points[i, 1] - points[k, 1]
            d[i] = min(d[i], np.sqrt(dx * dx + dy * dy))
    return chosen


def gen_grasp_cands(
    state: State,
    group: tuple[int, ...],
    gripper: GripperSpec,
    n_points: int = 25,
    n_theta: int = 12,
    reachable: Workspace | None = None,
) -> np.ndarray:
    """(K, 3) candidates [x, y, theta], K <= n_points * n_theta; theta is the
    closing-axis direction, n_theta values evenly over [0, pi). Centres
    outside ``reachable`` (the robot's pick area) are dropped."""
    group_v = [state.by_id(i).vertices for i in group]
    pts = np.vstack(group_v)
    hull = np.asarray(shapely.convex_hull(shapely.MultiPoint(pts)).exterior.coords)[:-1] if len(group_v) else pts
    if len(hull) < 3:
        hull = pts
    centres = hull_cover_points(hull, n_points)
    if reachable is not None:
        centres = centres[reachable.contains(centres)]
        if len(centres) == 0:
            return np.zeros((0, 3))
    thetas = np.arange(n_theta) * (np.pi / n_theta)
    cands = np.column_stack(
        [np.repeat(centres, n_theta, axis=0), np.tile(thetas, len(centres))]
    )
    # Broad phase: only objects that could reach a jaw of any candidate.
    centre = centres.mean(axis=0)
    spread = np.linalg.norm(centres - centre, axis=1).max()
    reach = gripper.max_opening / 2 + gripper.finger_thickness + gripper.pad_width / 2
    dist = np.linalg.norm(state.centroids() - centre, axis=1)
    near = [state.objects[i].vertices for i in np.flatnonzero(dist <= spread + reach + state.circumradii)]
    if near:
        hit = jaw_collisions(
            pad_vertices(near, max(N_V_MAX, max(len(v) for v in near))), cands, gripper.max_opening, gripper.pad_width, gripper.finger_thickness
        )
        cands = cands[~hit]
    return cands
