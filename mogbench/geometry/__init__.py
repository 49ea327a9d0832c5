"""Planar geometry of convex polygons and parallel-jaw grasps."""

from mogbench.geometry.diameter import min_final_diameter
from mogbench.geometry.polygon import (
    as_ccw_convex,
    edge_normals,
    min_width,
    polygon_area,
    polygon_centroid,
    rotate,
)

__all__ = [
    "as_ccw_convex",
    "edge_normals",
    "min_final_diameter",
    "min_width",
    "polygon_area",
    "polygon_centroid",
    "rotate",
]
