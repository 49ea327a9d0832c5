"""The camera image with the recovered polygons drawn on it (``perceive --png``)."""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from mogbench.perception.recover import PixelPolygon


def draw_polygons(image: np.ndarray, polygons: Sequence[PixelPolygon]) -> np.ndarray:
    """RGB copy of ``image`` with each polygon outlined (black, 1 px, sub-pixel
    placed), its vertices dotted and its id written at its centre."""
    out = np.ascontiguousarray(image).copy()
    shift = 4
    for k, p in enumerate(polygons):
        pts = np.round(p.uv * (1 << shift) - 0.5 * (1 << shift)).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(out, [pts], True, (0, 0, 0), 1, cv2.LINE_AA, shift)
        for q in pts.reshape(-1, 2):
            cv2.circle(out, tuple(int(a) for a in q), 2 << shift, (255, 255, 255), -1, cv2.LINE_AA, shift)
        c = p.uv.mean(axis=0)
        cv2.putText(out, str(k), (int(c[0]) - 4, int(c[1]) + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.35, (0, 0, 0), 1, cv2.LINE_AA)
    return out
