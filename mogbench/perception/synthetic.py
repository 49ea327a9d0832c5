"""A stand-in overhead image drawn with OpenCV: a test fixture for perception
that does not need MuJoCo, and a controlled check of what perception assumes
(anti-aliased edges, visible side walls, shading, sensor noise, touching
objects of the same colour).

Each prism is drawn as its visible side walls (darker: they face sideways,
the light comes from above) and then its top face, in world order; top faces
are never occluded because every object has the same height. Drawing at
``supersample`` times the resolution and averaging down gives the pixel
coverage anti-aliasing of a multisampled render.
"""

from __future__ import annotations

import colorsys
from collections.abc import Sequence

import cv2
import numpy as np

from mogbench.camera import D435_OVERHEAD, CameraSpec
from mogbench.state import State

TABLE_RGB = (200, 200, 196)


def palette(n: int = 10, saturation: float = 0.85, value: float = 0.9) -> np.ndarray:
    """(n, 3) uint8 RGB colours of n evenly spaced hues."""
    return np.array(
        [[round(255 * c) for c in colorsys.hsv_to_rgb(k / n, saturation, value)] for k in range(n)], dtype=np.uint8
    )


def render_synthetic(
    state: State,
    height: float,
    camera: CameraSpec = D435_OVERHEAD,
    *,
    colours: Sequence[Sequence[int]] | np.ndarray | None = None,
    wall_shade: float = 0.55,
    supersample: int = 4,
    noise_std: float = 0.0,
    random_state: np.random.Generator | None = None,
) -> np.ndarray:
    """(H, W, 3) uint8 RGB image of the state's prisms on a grey table.

    ``colours[k]`` is the RGB colour of ``state.objects[k]`` (default: the
    10-hue palette keyed by object id). ``noise_std`` > 0 adds Gaussian sensor
    noise [grey levels] drawn from ``random_state``.
    """
    if colours is None:
        pal = palette()
        colours = [pal[o.id % len(pal)] for o in state.objects]
    colours = np.asarray(colours, dtype=float).reshape(-1, 3)
    ss = int(supersample)
    img = np.empty((camera.height, camera.width, 3), np.uint8)
    img[:] = TABLE_RGB
    if not len(state):
        return img
    # Only the region holding objects is drawn at high resolution.
    corners = []
    for o in state.objects:
        for z in (0.0, height):
            corners.append(camera.world_to_pixel(np.column_stack([o.vertices, np.full(len(o.vertices), z)])))
    allc = np.vstack(corners)
    c0 = max(int(np.floor(allc[:, 0].min())) - 2, 0)
    r0 = max(int(np.floor(allc[:, 1].min())) - 2, 0)
    c1 = min(int(np.ceil(allc[:, 0].max())) + 2, camera.width)
    r1 = min(int(np.ceil(allc[:, 1].max())) + 2, camera.height)
    big = np.empty(((r1 - r0) * ss, (c1 - c0) * ss, 3), np.uint8)
    big[:] = TABLE_RGB
    shift = 4  # fillPoly fractional bits
    origin = np.array([c0, r0], float)

    def poly(uv: np.ndarray) -> np.ndarray:
        # A supersampled pixel (i, j) has its centre at ((i + 0.5) / ss) in image pixels.
        p = (uv - origin) * ss - 0.5
        return np.round(p * (1 << shift)).astype(np.int32).reshape(-1, 1, 2)

    for o, col in zip(state.objects, colours):
        v = o.vertices
        n = len(v)
        bottom = camera.world_to_pixel(np.column_stack([v, np.zeros(n)]))
        top = camera.world_to_pixel(np.column_stack([v, np.full(n, height)]))
        for k in range(n):
            j = (k + 1) % n
            wall = np.array([bottom[k], bottom[j], top[j], top[k]])
            cv2.fillPoly(big, [poly(wall)], tuple(float(c) * wall_shade for c in col), lineType=cv2.LINE_8, shift=shift)
    for o, col in zip(state.objects, colours):
        top = camera.world_to_pixel(np.column_stack([o.vertices, np.full(len(o.vertices), height)]))
        cv2.fillPoly(big, [poly(top)], tuple(float(c) for c in col), lineType=cv2.LINE_8, shift=shift)
    img[r0:r1, c0:c1] = cv2.resize(big, (c1 - c0, r1 - r0), interpolation=cv2.INTER_AREA)
    if noise_std > 0:
        if random_state is None:
            raise ValueError("noise_std > 0 needs an explicit random_state")
        noisy = img.astype(np.float32) + random_state.normal(0.0, noise_std, img.shape).astype(np.float32)
        img = np.clip(np.round(noisy), 0, 255).astype(np.uint8)
    return img
