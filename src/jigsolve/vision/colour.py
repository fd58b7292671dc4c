"""The colour just inside a piece's boundary: the picture along its sides.

Beyond the paper, whose pieces are apictorial: when the fronts carry a
picture, the colours just inside two mating sides continue each other
(:mod:`jigsolve.match.picture` uses them beside the shapes).  They are read
where the scan is in memory, during segmentation: at every boundary point, at
a few depths along the inward normal, in CIE Lab (L 0-100), so that distances
are roughly perceptual ("delta E").  Each side's samples then take the colour
of their nearest boundary point.
"""

from __future__ import annotations

import cv2
import numpy as np
from scipy.spatial import cKDTree


def rgb_to_lab(rgb: np.ndarray) -> np.ndarray:
    """RGB colours (..., 3), uint8 or 0-255 floats, as CIE Lab float32 (L 0-100)."""
    c = np.asarray(rgb, np.float32).reshape(-1, 1, 3) / 255.0
    return cv2.cvtColor(c, cv2.COLOR_RGB2Lab).reshape(np.shape(rgb))


def boundary_normals(boundary: np.ndarray, arm: int = 8) -> np.ndarray:
    """Unit normals (m, 2) of a closed boundary pointing into the region it encloses (either orientation).

    Tangents are central differences over ``arm`` samples each way (about a pixel apart on the
    vision's boundaries), which steadies them on a pixel-rough boundary.
    """
    b = np.asarray(boundary, float)
    t = np.roll(b, -arm, axis=0) - np.roll(b, arm, axis=0)
    t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-12)
    x, y = b[:, 0], b[:, 1]
    area = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    # Positive signed area in x, y: the inside is left of the direction of travel (tangent turned +90 deg).
    left = np.c_[-t[:, 1], t[:, 0]]
    return left if area > 0 else -left


def boundary_colours(rgb: np.ndarray, boundary: np.ndarray, offsets_px: tuple[float, ...] = (4.0, 8.0)) -> np.ndarray:
    """Mean Lab colour (m, 3) at ``offsets_px`` inside a closed ``boundary`` (m, 2; x, y in ``rgb``'s pixels).

    Parameters
    ----------
    rgb : ndarray (H, W, 3) uint8
        The scan.
    boundary : ndarray (m, 2)
        The piece's boundary, source pixels.
    offsets_px : tuple of float
        Depths along the inward normal, px: deep enough to miss the cut's shadow and edge, shallow
        enough to stay in the strip that continues across the mating.
    """
    return boundary_reading(rgb, boundary, offsets_px, ())[0]


def boundary_reading(rgb: np.ndarray, boundary: np.ndarray, offsets_px: tuple[float, ...],
                     strip_depths_px: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray | None]:
    """The colours of :func:`boundary_colours` and the strip: Lab colours (m, len(strip_depths_px), 3) at
    each of ``strip_depths_px`` inside the ``boundary`` (None when there are none), each depth read once.

    The strip carries the colour gradients that continue across a mating (Gallagher 2012's compatibility,
    :func:`jigsolve.match.picture.gradient_compatibility`).
    """
    b = np.asarray(boundary, float)
    n = boundary_normals(b)
    depths = sorted(set(offsets_px) | set(strip_depths_px))
    img, origin = _remappable(rgb, b, max(depths, default=0.0))
    layer = {d: _remap_points(img, (b + d * n).astype(np.float32) - origin) for d in depths}
    acc = np.zeros((len(b), 3), np.float32)
    for o in offsets_px:
        acc += layer[o]
    colours = rgb_to_lab(acc / max(len(offsets_px), 1))
    strip = rgb_to_lab(np.stack([layer[d] for d in strip_depths_px], axis=1)) if strip_depths_px else None
    return colours, strip


REMAP_LIMIT = 32767   # OpenCV's remap takes neither images nor maps longer than this


def _remappable(rgb: np.ndarray, points: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """The image (its first 3 channels), cropped round ``points`` only when it is too large for remap."""
    img = np.ascontiguousarray(rgb[..., :3])
    h, w = img.shape[:2]
    if h < REMAP_LIMIT and w < REMAP_LIMIT:
        return img, np.zeros(2, np.float32)
    lo = np.clip(np.floor(points.min(axis=0) - margin - 2), 0, [w - 1, h - 1]).astype(int)
    hi = np.clip(np.ceil(points.max(axis=0) + margin + 3), 1, [w, h]).astype(int)
    if np.any(hi - lo >= REMAP_LIMIT):
        raise ValueError(f"a piece {hi[0] - lo[0]} x {hi[1] - lo[1]} px is too large to read its colours")
    return np.ascontiguousarray(img[lo[1]:hi[1], lo[0]:hi[0]]), lo.astype(np.float32)


def _remap_points(img: np.ndarray, q: np.ndarray, width: int = 4096) -> np.ndarray:
    """Bilinear colours (m, 3) at points ``q`` (m, 2), the maps laid out in rows of ``width`` for any m."""
    m = len(q)
    rows = max(1, -(-m // width))
    pad = np.zeros((rows * width, 2), np.float32)
    pad[:m] = q
    mx, my = pad[:, 0].reshape(rows, width), pad[:, 1].reshape(rows, width)
    out = cv2.remap(img, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    return out.reshape(rows * width, -1)[:m].astype(np.float32)


def side_colours(boundary: np.ndarray, colours: np.ndarray, side_points: list[np.ndarray]) -> list[np.ndarray]:
    """Each side's colour profile (n, 3): the colour of the boundary point nearest each of its samples.

    ``boundary`` (m, 2) and ``colours`` (m, 3) or (m, depths, 3): points with known colours, e.g. from
    :func:`boundary_reading`, or a piece's old side samples; ``side_points`` in the same pixels.
    """
    tree = cKDTree(np.asarray(boundary, float))
    return [np.asarray(colours)[tree.query(np.asarray(p, float))[1]] for p in side_points]
