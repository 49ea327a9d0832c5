"""Seeded random scenes, exactly as the paper's footnote in Sec. VII-A:

    "For each cluster, we first randomly select an orientation for the
    diameter of that cluster and an ordered subset of all 58 objects without
    replacement to place in that cluster. We then randomly sample points
    along the diameter of that cluster, with uniform noise [-0.9, 0.9] cm
    perpendicular to that diameter, to be the center of the longest edge for
    that object. For each object in the cluster, we sample a random
    orientation in [-pi/2, pi/2]."

Choices the paper leaves open, and ours:
- Cluster sizes: a random composition of the 58 objects into 17 clusters of
  1..``max_cluster_size`` objects (every object ends up on the table); the
  ordered subsets are consecutive runs of one random permutation.
- Diameter length: ``spacing`` per object, so that a cluster is packed the
  way the paper's photos show (objects touching or nearly so).
- Orientation: an object's longest edge is first laid along the diameter
  with the body on the diameter's left, then rotated by the sampled angle
  about the centre of that edge.
- Non-overlap: objects keep ``clearance`` from each other (so the simulator
  starts without penetration); clusters are non-overlapping in that their
  convex hulls keep the same clearance. An object that cannot be placed is
  resampled up to ``object_attempts`` times, then its whole cluster up to
  ``cluster_attempts`` times, then the scene up to ``scene_attempts`` times;
  after that ``SceneGenerationError``.

All randomness flows from one ``numpy.random.Generator`` built from the seed,
so the same seed gives the same scene, byte for byte.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import shapely

from mogbench.errors import SceneGenerationError
from mogbench.geometry.polygon import rotate
from mogbench.scene.format import DEFAULT_WORKSPACE, Scene, SceneObject, Workspace
from mogbench.scene.objects import ObjectSet, ObjectSpec, load_object_set

GENERATOR_VERSION = "mogbench.scenegen/1"


@dataclass(frozen=True)
class SceneParams:
    n_clusters: int = 17
    max_cluster_size: int = 6
    perpendicular_noise: float = 0.009
    """Half-width of the uniform noise perpendicular to the diameter [m] (paper: 0.9 cm)."""
    spacing: float = 0.024
    """Diameter length per object in the cluster [m]."""
    clearance: float = 0.001
    """Minimum gap between objects [m]."""
    object_attempts: int = 60
    cluster_attempts: int = 40
    scene_attempts: int = 20


def cluster_sizes(n_objects: int, n_clusters: int, max_size: int, rng: np.random.Generator) -> list[int]:
    if not n_clusters <= n_objects <= n_clusters * max_size:
        raise SceneGenerationError(
            f"cannot split {n_objects} objects into {n_clusters} clusters of 1..{max_size} objects"
        )
    sizes = np.ones(n_clusters, dtype=int)
    for _ in range(n_objects - n_clusters):
        open_ = np.flatnonzero(sizes < max_size)
        sizes[rng.choice(open_)] += 1
    return sizes.tolist()


def longest_edge_frame(spec: ObjectSpec) -> np.ndarray:
    """The object's vertices with the centre of its longest edge at the origin,
    that edge along +x and the body on +y (CCW polygons lie left of each edge)."""
    v = spec.vertices
    e = np.roll(v, -1, axis=0) - v
    k = int(np.argmax(np.linalg.norm(e, axis=1)))
    mid = v[k] + e[k] / 2
    return rotate(v - mid, -float(np.arctan2(e[k, 1], e[k, 0])))


def _place_cluster(
    specs: list[ObjectSpec],
    placed: list[shapely.Geometry],
    hulls: list[shapely.Geometry],
    workspace: Workspace,
    params: SceneParams,
    rng: np.random.Generator,
) -> tuple[list[np.ndarray], list[float], np.ndarray, float] | None:
    (x0, x1), (y0, y1) = workspace.x, workspace.y
    length = params.spacing * len(specs)
    centre = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1)])
    direction = float(rng.uniform(-np.pi, np.pi))
    axis = np.array([np.cos(direction), np.sin(direction)])
    normal = np.array([-axis[1], axis[0]])
    ws = shapely.box(x0, y0, x1, y1)
    mine: list[shapely.Geometry] = []
    verts: list[np.ndarray] = []
    yaws: list[float] = []
    others = shapely.STRtree(placed) if placed else None
    for spec in specs:
        local = longest_edge_frame(spec)
        for _ in range(params.object_attempts):
            s = rng.uniform(-length / 2, length / 2)
            noise = rng.uniform(-params.perpendicular_noise, params.perpendicular_noise)
            phi = float(rng.uniform(-np.pi / 2, np.pi / 2))
            yaw = direction + phi
            v = rotate(local, yaw) + centre + s * axis + noise * normal
            poly = shapely.Polygon(v)
            if not ws.contains(poly):
                continue
            if any(shapely.distance(poly, m) < params.clearance for m in mine):
                continue
            if others is not None and len(others.query(poly, predicate="dwithin", distance=params.clearance)):
                continue
            mine.append(poly)
            verts.append(v)
            yaws.append(yaw)
            break
        else:
            return None
    hull = shapely.convex_hull(shapely.MultiPolygon(mine))
    if any(shapely.distance(hull, h) < params.clearance for h in hulls):
        return None
    return verts, yaws, centre, direction


def _try_scene(
    object_set: ObjectSet, seed: int, workspace: Workspace, params: SceneParams, rng: np.random.Generator
) -> Scene | None:
    sizes = cluster_sizes(len(object_set), params.n_clusters, params.max_cluster_size, rng)
    order = rng.permutation(len(object_set))
    objects: list[SceneObject] = []
    placed: list[shapely.Geometry] = []
    hulls: list[shapely.Geometry] = []
    clusters: list[dict] = []
    start = 0
    for c, size in enumerate(sizes):
        specs = [object_set.by_id(int(i)) for i in order[start : start + size]]
        start += size
        for _ in range(params.cluster_attempts):
            got = _place_cluster(specs, placed, hulls, workspace, params, rng)
            if got is not None:
                break
        else:
            return None
        verts, yaws, centre, direction = got
        polys = [shapely.Polygon(v) for v in verts]
        placed.extend(polys)
        hulls.append(shapely.convex_hull(shapely.MultiPolygon(polys)))
        clusters.append(
            {
                "id": c,
                "centre": np.round(centre, 6).tolist(),
                "direction": round(direction, 6),
                "length": round(params.spacing * size, 6),
                "objects": [s.id for s in specs],
            }
        )
        for spec, v, yaw, poly in zip(specs, verts, yaws, polys):
            cen = poly.centroid
            wrapped = float((yaw + np.pi) % (2 * np.pi) - np.pi)
            objects.append(
                SceneObject(spec.id, v, spec.height, spec.mass, c, (float(cen.x), float(cen.y), wrapped))
            )
    return Scene(
        objects=tuple(objects),
        seed=seed,
        workspace=workspace,
        clusters=tuple(clusters),
        generator={"version": GENERATOR_VERSION, **asdict(params)},
    )


def generate_scene(
    seed: int,
    object_set: ObjectSet | None = None,
    workspace: Workspace = DEFAULT_WORKSPACE,
    params: SceneParams = SceneParams(),
) -> Scene:
    """A random 17-cluster scene of the whole object set, from ``seed``."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise SceneGenerationError(f"scene seed must be a non-negative integer, got {seed!r}")
    object_set = object_set or load_object_set()
    rng = np.random.default_rng(np.random.SeedSequence(int(seed)))
    for _ in range(params.scene_attempts):
        scene = _try_scene(object_set, int(seed), workspace, params, rng)
        if scene is not None:
            # Round-trip through the stored precision so that a generated scene
            # and the same scene read back from its file are identical.
            from mogbench.scene.format import parse_scene

            return parse_scene(scene.to_json(), source=f"generated scene {seed}")
    raise SceneGenerationError(
        f"could not place {len(object_set)} objects in {params.n_clusters} clusters on "
        f"{workspace.x} x {workspace.y} m after {params.scene_attempts} attempts (seed {seed}); "
        "enlarge the workspace or reduce the cluster spacing"
    )
