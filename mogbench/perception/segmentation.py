"""Colour segmentation: overhead image -> one pixel region per object top face.

Objects are saturated colours on a light-grey table (the paper's Sec. VI:
"color segmentation to isolate objects"). Three things make the obvious
threshold-and-label insufficient, and each has a step here:

* Side walls. Seen in perspective, the walls of a 20 mm prism near the image
  edge show up to ~8 mm beside its top face, in the same hue. Lit from above
  they are darker, so each pixel is given to the nearest of three colours
  (the hue class's top-face colour, its wall colour, the table); only top-face
  pixels are kept, which also puts anti-aliased edges at 50 % coverage.
* Touching objects of different colours: pixels are split by hue class
  (the peaks of the image's hue histogram, so no palette is hard-coded).
* Touching objects of the same colour merge into one region, which is not
  convex: it is cut at its convexity defects (``split_touching``).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from mogbench.errors import PerceptionError


@dataclass(frozen=True)
class SegmentationConfig:
    min_chroma: int = 28
    """max(R,G,B) - min(R,G,B) above which a pixel may belong to an object."""
    min_area_px: int = 40
    """Regions smaller than this are colour fringes, not objects."""
    min_thickness_px: float = 3.0
    """A region must contain a disc of this radius (objects are >= 15 mm wide)."""
    hue_peak_min_px: int = 80
    """Pixels a hue-histogram peak needs to count as a colour class."""
    hue_peak_separation: int = 8
    """Minimum distance between colour classes, in HSV_FULL hue units (0..255)."""
    split_min_defect_px: float = 1.6
    """Convexity defects deeper than this mean two objects share one region."""
    split_min_excess_px: float = 8.0
    split_min_excess_frac: float = 0.03
    """A region is only cut when its convex hull exceeds it by this much
    (px^2, and fraction of its area)."""
    max_split_depth: int = 6
    upsample: int = 4
    """Sub-pixel factor: the top-face coverage is interpolated on a grid this
    many times finer than the image and traced at 50 %."""


@dataclass(frozen=True)
class ObjectRegion:
    contour: np.ndarray
    """(m, 2) float sub-pixel boundary points (u, v) in continuous pixel
    coordinates (pixel centres at +0.5), in contour order."""
    sample_px: float
    """Spacing of the grid the contour was traced on [px]."""
    hue_class: int
    area_px: int
    split: bool
    """True when the region was cut out of a same-colour cluster."""


def check_image(image: np.ndarray) -> np.ndarray:
    if not isinstance(image, np.ndarray) or image.ndim != 3 or image.shape[2] != 3:
        raise PerceptionError(f"expected an (H, W, 3) RGB image, got {getattr(image, 'shape', type(image))}")
    if image.dtype != np.uint8:
        raise PerceptionError(f"expected a uint8 image, got dtype {image.dtype}")
    return np.ascontiguousarray(image)


def hue_peaks(hue: np.ndarray, min_px: int, separation: int) -> np.ndarray:
    """Colour classes: the peaks of the circular hue histogram (0..255)."""
    hist = np.bincount(hue.ravel(), minlength=256).astype(float)
    kernel = np.array([1.0, 2.0, 3.0, 2.0, 1.0])
    smooth = np.convolve(np.concatenate([hist[-2:], hist, hist[:2]]), kernel, mode="valid")
    is_peak = (smooth >= np.roll(smooth, 1)) & (smooth > np.roll(smooth, -1))
    window = np.convolve(np.concatenate([hist[-separation:], hist, hist[:separation]]), np.ones(2 * separation + 1), "valid")
    cands = np.flatnonzero(is_peak & (window >= min_px))
    chosen: list[int] = []
    for c in cands[np.argsort(-smooth[cands], kind="stable")]:
        if all(min(abs(c - p), 256 - abs(c - p)) >= separation for p in chosen):
            chosen.append(int(c))
    return np.array(sorted(chosen), dtype=int)


def _largest_contour(mask: np.ndarray) -> np.ndarray:
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    return max(contours, key=len).reshape(-1, 2)


def _hull_excess(mask: np.ndarray) -> float:
    c = _largest_contour(mask)
    return float(cv2.contourArea(cv2.convexHull(c))) - float(cv2.contourArea(c))


def _opened(mask: np.ndarray) -> np.ndarray:
    """The region without its spurs narrower than 3 px (see split_touching)."""
    return cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))


def _deep_defects(contour: np.ndarray, min_depth: float) -> np.ndarray:
    if len(contour) < 8:
        return np.zeros(0, int)
    hull = np.sort(cv2.convexHull(contour.reshape(-1, 1, 2), returnPoints=False).ravel())
    if len(hull) < 3:
        return np.zeros(0, int)
    try:
        d = cv2.convexityDefects(contour.reshape(-1, 1, 2), hull.reshape(-1, 1).astype(np.int32))
    except cv2.error:
        return np.zeros(0, int)
    if d is None:
        return np.zeros(0, int)
    d = d.reshape(-1, 4)
    return d[d[:, 3] / 256.0 >= min_depth, 2]


def _cut(mask: np.ndarray, p: np.ndarray, q: np.ndarray, min_area: int) -> list[np.ndarray] | None:
    """Cut ``mask`` along segment p-q; pieces with the cut pixels given back by side."""
    cut = mask.copy()
    cv2.line(cut, tuple(int(round(a)) for a in p), tuple(int(round(a)) for a in q), 0, 1, cv2.LINE_8)
    n, lab, stats, cent = cv2.connectedComponentsWithStats(cut, connectivity=4)
    big = [i for i in range(1, n) if stats[i, cv2.CC_STAT_AREA] >= min_area]
    if len(big) < 2:
        return None
    rows, cols = np.nonzero(mask)
    owner = lab[rows, cols]
    keep = np.isin(owner, big)
    # Pixels on the cut (or in crumbs) go to the biggest piece on their side of the line.
    d = q - p
    side = np.sign(d[0] * (rows - p[1]) - d[1] * (cols - p[0]))
    piece_side = {i: np.sign(d[0] * (cent[i, 1] - p[1]) - d[1] * (cent[i, 0] - p[0])) for i in big}
    pieces = []
    for i in big:
        sel = owner == i
        same = [j for j in big if piece_side[j] == piece_side[i]]
        if max(same, key=lambda j: stats[j, cv2.CC_STAT_AREA]) == i:
            sel = sel | (~keep & (side == piece_side[i]))
        m = np.zeros_like(mask)
        m[rows[sel], cols[sel]] = 1
        pieces.append(m)
    return pieces


def _ray_end(mask: np.ndarray, p: np.ndarray, direction: np.ndarray) -> np.ndarray | None:
    """Where a ray from p into the region first leaves it."""
    u = direction / max(np.linalg.norm(direction), 1e-9)
    h, w = mask.shape
    for t in np.arange(2.0, 2.0 * max(h, w), 0.5):
        c, r = p + t * u
        ci, ri = int(round(c)), int(round(r))
        if not (0 <= ri < h and 0 <= ci < w) or not mask[ri, ci]:
            return p + (t + 0.5) * u
    return None


def split_touching(mask: np.ndarray, config: SegmentationConfig, depth: int = 0) -> list[np.ndarray]:
    """Cut a region holding several touching same-colour convex objects into
    one region each. Two convex polygons in contact leave reflex corners at
    the ends of the contact; the contact runs between two of them, or along
    the continuation of an edge at one of them (when the other end is not
    reflex). The candidate cut whose pieces are most convex wins."""
    # Notches are looked for on the region opened by a 3x3 square: a wall or
    # fringe pixel classed as top face and touching the face at one corner is
    # a 1-2 px spur whose hull excess and convexity defect look like two
    # touching objects' notch, and a lone convex prism was cut in two by it
    # (benchmark scenes 2 and 3). The V-shaped notch between two touching
    # convex objects survives the opening; the cuts are made in the region itself.
    opened = _opened(mask)
    if not opened.any():
        return [mask]
    contour = _largest_contour(opened)
    far = _deep_defects(contour, config.split_min_defect_px)
    if len(far) == 0 or depth >= config.max_split_depth:
        return [mask]
    excess0 = _hull_excess(opened)
    # A digitised convex object has a few px^2 of hull excess along its edges;
    # the notches of two touching objects are bigger.
    if excess0 < max(config.split_min_excess_px, config.split_min_excess_frac * float(mask.sum())):
        return [mask]
    pts = contour[far].astype(float)
    cuts: list[tuple[np.ndarray, np.ndarray]] = []
    for i in range(len(pts)):
        for j in range(i + 1, len(pts)):
            d = pts[j] - pts[i]
            n = np.linalg.norm(d)
            if n > 2.0:
                e = d / n * 1.5
                cuts.append((pts[i] - e, pts[j] + e))
        m = len(contour)
        for s in (-5, 5):
            nb = contour[(far[i] + s) % m].astype(float)
            end = _ray_end(mask, pts[i], pts[i] - nb)
            if end is not None:
                u = (pts[i] - nb) / max(np.linalg.norm(pts[i] - nb), 1e-9)
                cuts.append((pts[i] - 1.5 * u, end))
    best, best_score = None, 0.5 * excess0
    for p, q in cuts:
        pieces = _cut(mask, p, q, config.min_area_px)
        if pieces is None:
            continue
        opened_pieces = [_opened(pc) for pc in pieces]
        score = sum(_hull_excess(o) for o in opened_pieces if o.any()) + 0.25 * np.linalg.norm(q - p)
        if score < best_score:
            best, best_score = pieces, score
    if best is None:
        return [mask]
    out: list[np.ndarray] = []
    for pc in best:
        out.extend(split_touching(pc, config, depth + 1))
    return out


def segment_objects(image: np.ndarray, config: SegmentationConfig = SegmentationConfig()) -> list[ObjectRegion]:
    """One ``ObjectRegion`` per object top face found in an RGB image."""
    img = check_image(image)
    r, g, b = cv2.split(img)
    vmax = cv2.max(cv2.max(r, g), b)
    vmin = cv2.min(cv2.min(r, g), b)
    chroma = cv2.subtract(vmax, vmin)
    rows, cols = np.nonzero(chroma > config.min_chroma)
    if len(rows) < config.min_area_px:
        return []
    hue = cv2.cvtColor(img, cv2.COLOR_RGB2HSV_FULL)[rows, cols, 0].astype(int)
    peaks = hue_peaks(hue, config.hue_peak_min_px, config.hue_peak_separation)
    if not len(peaks):
        return []
    dist = np.abs(hue[:, None] - peaks[None, :])
    cls = np.argmin(np.minimum(dist, 256 - dist), axis=1)

    px = img[rows, cols].astype(np.float32)
    v = vmax[rows, cols]
    bg_sel = chroma[::4, ::4] <= config.min_chroma // 2
    table = np.median(img[::4, ::4][bg_sel], axis=0).astype(np.float32) if bg_sel.any() else np.full(3, 200.0, np.float32)
    faces = np.empty((len(peaks), 3), np.float32)
    walls = np.empty((len(peaks), 3), np.float32)
    top = np.zeros(len(rows), bool)
    for k in range(len(peaks)):
        sel = np.flatnonzero(cls == k)
        vk = v[sel]
        faces[k] = np.median(px[sel[vk >= np.median(vk)]], axis=0)
        dark = sel[vk < 0.8 * faces[k].max()]
        walls[k] = np.median(px[dark], axis=0) if len(dark) >= 20 else 0.55 * faces[k]
        p = px[sel]
        d_face = ((p - faces[k]) ** 2).sum(axis=1)
        d_other = np.minimum(((p - walls[k]) ** 2).sum(axis=1), ((p - table) ** 2).sum(axis=1))
        top[sel] = d_face < d_other
    prototypes = np.vstack([faces, walls, table[None]])

    labels = np.zeros(chroma.shape, np.uint8)
    labels[rows[top], cols[top]] = (cls[top] + 1).astype(np.uint8)
    n, comp, stats, _ = cv2.connectedComponentsWithStats((labels > 0).astype(np.uint8), connectivity=8)
    regions: list[ObjectRegion] = []
    hgt, wid = chroma.shape
    for i in range(1, n):
        x0, y0, w, h, area = stats[i]
        if area < config.min_area_px:
            continue
        x0, y0 = max(x0 - 2, 0), max(y0 - 2, 0)
        x1, y1 = min(x0 + w + 4, wid), min(y0 + h + 4, hgt)
        in_comp = comp[y0:y1, x0:x1] == i
        lab = labels[y0:y1, x0:x1]
        roi = img[y0:y1, x0:x1].astype(np.float32)
        for c in np.unique(lab[in_comp]):
            cmask = in_comp & (lab == c)
            nc, sub, sstats, _ = cv2.connectedComponentsWithStats(cmask.astype(np.uint8), connectivity=8)
            cover = None
            for j in range(1, nc):
                if sstats[j, cv2.CC_STAT_AREA] < config.min_area_px:
                    continue
                pieces = split_touching((sub == j).astype(np.uint8), config)
                for pc in pieces:
                    area_pc = int(pc.sum())
                    if area_pc < config.min_area_px:
                        continue
                    if cv2.distanceTransform(np.pad(pc, 1), cv2.DIST_L2, 3).max() < config.min_thickness_px:
                        continue
                    if cover is None:
                        cover = face_coverage(roi, int(c) - 1, prototypes)
                    contour = _subpixel_contour(pc, cmask, cover, config.upsample)
                    regions.append(ObjectRegion(contour + np.array([x0, y0]), 1.0 / config.upsample, int(c) - 1, area_pc, len(pieces) > 1))
    return regions


def face_coverage(roi: np.ndarray, k: int, prototypes: np.ndarray) -> np.ndarray:
    """Fraction of each pixel covered by the top face of colour class k.

    A pixel on an edge is a mix a*F + (1-a)*B of the face colour F and one
    other colour B (table, a wall, another face): its distances to them are
    (1-a)|F-B| and a|F-B|, so a = d_B / (d_F + d_B), with B the nearest other
    prototype. Exact for two-colour mixes, whatever the neighbour is."""
    p = roi.reshape(-1, 3)
    d = np.sqrt(((p[:, None, :] - prototypes[None, :, :]) ** 2).sum(axis=2))
    d_face = d[:, k].copy()
    d[:, k] = np.inf
    d_other = d.min(axis=1)
    return (d_other / np.maximum(d_face + d_other, 1e-6)).reshape(roi.shape[:2]).astype(np.float32)


def _subpixel_contour(piece: np.ndarray, class_mask: np.ndarray, cover: np.ndarray, up: int) -> np.ndarray:
    """The 50 % coverage line around one piece, traced on an ``up`` times finer
    grid of bilinearly interpolated coverage, in ROI continuous coordinates."""
    own = cv2.dilate(piece, np.ones((3, 3), np.uint8)).astype(bool) & ~(class_mask & ~piece.astype(bool))
    c = np.where(own, cover, 0.0).astype(np.float32)
    fine = cv2.resize(c, None, fx=up, fy=up, interpolation=cv2.INTER_LINEAR)
    binary = (fine > 0.5).astype(np.uint8)
    if not binary.any():
        return (_largest_contour(piece) + 0.5).astype(float)
    return (_largest_contour(binary).astype(float) + 0.5) / up
