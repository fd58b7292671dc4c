"""Sub-pixel boundary of one piece (Burdea & Wolfson, II-B 2).

The boundary is the iso-line of the colour distance halfway between the
local background and the piece, found by marching squares
(:func:`skimage.measure.find_contours`) inside a narrow band around the
segmented blob, so holes and dark print inside the piece cannot break it.
"""

from __future__ import annotations

import cv2
import numpy as np
from skimage import measure

from .segment import disk, erode_disk


def signed_area(points: np.ndarray) -> float:
    """Shoelace area in image axes (y down): negative for counter-clockwise on screen.

    Parameters
    ----------
    points : ndarray (n, 2)
        A closed polygon, first point not repeated.

    Returns
    -------
    float
        Its signed area, in the points' units squared.
    """
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def resample_closed(points: np.ndarray, spacing: float) -> np.ndarray:
    """Resample a closed polyline at equal arclength, about ``spacing`` apart (first point kept).

    Parameters
    ----------
    points : ndarray (n, 2)
        A closed polyline, first point not repeated.
    spacing : float
        The wanted distance between samples, in the points' units.

    Returns
    -------
    ndarray (m, 2)
    """
    p = np.vstack([points, points[:1]])
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    n = max(8, int(round(s[-1] / spacing)))
    t = np.linspace(0.0, s[-1], n, endpoint=False)
    return np.stack([np.interp(t, s, p[:, 0]), np.interp(t, s, p[:, 1])], axis=1)


def resample_open(points: np.ndarray, n: int) -> np.ndarray:
    """``n`` points at equal arclength along an open polyline, both ends included.

    Parameters
    ----------
    points : ndarray (k, 2)
        An open polyline.
    n : int
        Points wanted.

    Returns
    -------
    ndarray (n, 2)
    """
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(t, s, points[:, 0]), np.interp(t, s, points[:, 1])], axis=1)


def piece_boundary(distance: np.ndarray, blob: np.ndarray, lab: np.ndarray | None = None, band: int = 3,
                   plain_spread: float = 6.0, on_lid: bool = False, shadow_chroma: float = 6.0,
                   local: float = 0.0) -> np.ndarray:
    """Closed sub-pixel boundary of one blob, counter-clockwise on screen.

    Parameters
    ----------
    distance : ndarray (h, w)
        Colour distance to the background in a crop around the blob.
    blob : ndarray (h, w) of bool
        The blob's filled mask in the same crop (not touching the crop's edge).
    lab : ndarray (h, w, 3), optional
        The crop in CIELAB.  For a plain piece (its interior's colours spread
        less than ``plain_spread``) the boundary is then the iso-line halfway
        along the colour axis from background to piece, which leaves out a
        shadow or halo (grey on a white lid) that the blob may include.
    band : int
        Half-width, px, of the band around the blob's edge where the iso-line
        is sought when the piece is printed.
    plain_spread : float
        Median colour spread (Lab units) below which a piece counts as plain; on a lid, not when a fifth
        of it lies 3 times this far from its median colour (half a piece dark, the rest in other colours:
        its median is the dark, and its grey print would be taken for shadow).
    shadow_chroma : float
        Pixels darker than the background and within this chroma distance of
        it (Lab a, b) are taken for shadow, not piece, when ``on_lid``.
    on_lid : bool
        The scan's background is a white scanner lid (see
        :func:`jigsolve.vision.segment.is_scanner_lid`), where pieces cast
        wide shadows.
    local : float
        For a printed piece, over 0: the iso-line halfway to the print just
        inside (a Gaussian-weighted mean over this many px) instead of to the
        piece's median, so that a pale tab beside dark print keeps its edge
        (every printed piece on a scanner lid, and the blobs the cut edges
        made or mended, :mod:`jigsolve.vision.cut_edge`).

    Returns
    -------
    ndarray of shape (n, 2)
        (x, y) in crop pixels, first point not repeated.
    """
    k = disk(band)
    m = blob.astype(np.uint8)
    outer = cv2.dilate(m, k).astype(bool)
    ring_out = outer & ~blob
    depth = max(band, int(0.08 * np.sqrt(m.sum())))
    deep = erode_disk(m, depth).astype(bool)
    if lab is not None and deep.sum() > 50 and ring_out.any():
        img = _colour_axis_image(distance, lab, m, k, ring_out, deep, plain_spread, on_lid, shadow_chroma)
        if img is not None:
            return _finish(img, outer, 0.5, 0.0)
    # A printed piece: halfway in colour distance between the background and the piece.
    inner = cv2.erode(m, k).astype(bool)
    bg_level = float(np.median(distance[ring_out])) if ring_out.any() else 0.0
    fg_level = float(np.median(distance[inner])) if inner.any() else float(distance[blob].max())
    if local > 0 and inner.any():
        return _finish(_to_local_print(distance, inner, bg_level, fg_level, local), outer, 0.5, 0.0)
    level = 0.5 * (bg_level + fg_level)
    img = distance.astype(float).copy()
    img[inner] = max(fg_level, level + 1.0)
    return _finish(img, outer, level, min(bg_level, level - 1.0))


def _colour_axis_image(distance: np.ndarray, lab: np.ndarray, m: np.ndarray, k: np.ndarray, ring_out: np.ndarray,
                       deep: np.ndarray, plain_spread: float, on_lid: bool, shadow_chroma: float) -> np.ndarray | None:
    """For a plain piece, each pixel's place along the colour axis from background (0) to piece (1), all but
    the band round the edge forced to the piece; None for a printed piece (its colours spread too much)."""
    inside = [lab[..., c][deep] for c in range(3)]   # channel by channel: contiguous, twice as fast to median
    piece = np.array([np.median(v) for v in inside], np.float32)
    off = np.sqrt(sum((v - x) ** 2 for v, x in zip(inside, piece)))
    spread = float(np.median(off))
    if on_lid and np.mean(off > 3 * plain_spread) >= 0.2:
        return None
    bg = np.array([np.median(lab[..., c][ring_out]) for c in range(3)], np.float32)
    axis = piece - bg
    norm2 = float(axis @ axis)
    if not (spread < plain_spread and norm2 > 1e-6):
        return None
    img = ((lab - bg) @ axis / norm2).astype(float)
    if on_lid:
        # A white scanner lid: pieces cast wide shadows (the background darkened,
        # same hue) that the blob includes, even across the mouth of a blank.
        # Leave shadow to the colour axis; other colours clearly off the
        # background count as piece.  Only inside the band, so the sub-pixel
        # edge itself is left to the colour axis.
        delta = lab - bg
        shadow = (delta[..., 0] < 0) & (np.hypot(delta[..., 1], delta[..., 2]) < shadow_chroma)
        mid = 0.5 * (float(np.median(distance[ring_out])) + float(np.median(distance[deep])))
        clearly_piece = cv2.erode(m, k).astype(bool) & ~shadow & (distance > mid)
        img[clearly_piece] = np.maximum(img[clearly_piece], 1.0)
    else:
        # Shadows are faint off a lid: force all but the band, as for a printed piece, so
        # that dark print at the edge of a mostly plain piece cannot cut in (toystory-48).
        inner = cv2.erode(m, k).astype(bool)
        img[inner] = np.maximum(img[inner], 1.0)
    return img


def _to_local_print(distance: np.ndarray, inner: np.ndarray, bg_level: float, fg_level: float,
                    sigma: float) -> np.ndarray:
    """The colour distance as a fraction of the way from the background to the print just inside (a
    Gaussian-weighted mean of the blob's inside, ``sigma`` px), the inside forced to 1: the edge of a pale
    tab beside dark print lies halfway to the tab's own colour, not to the piece's median."""
    weight = cv2.GaussianBlur(inner.astype(np.float32), (0, 0), sigma)
    near = cv2.GaussianBlur(np.where(inner, distance, 0).astype(np.float32), (0, 0), sigma)
    fg = np.where(weight > 1e-3, near / np.maximum(weight, 1e-6), fg_level)
    img = ((distance - bg_level) / np.maximum(fg - bg_level, 1e-3)).astype(float)
    img[inner] = np.maximum(img[inner], 1.0)
    return img


def _finish(img: np.ndarray, outer: np.ndarray, level: float, lo: float) -> np.ndarray:
    img[~outer] = lo
    c = _outer_contour(img, level)
    if c is None:
        raise ValueError("no boundary found")
    return c


def _outer_contour(img: np.ndarray, level: float) -> np.ndarray | None:
    """The longest iso-line of ``img`` at ``level``, counter-clockwise on screen, or None."""
    contours = measure.find_contours(img, level)
    if not contours:
        return None
    c = max(contours, key=len)[:, ::-1]
    if np.allclose(c[0], c[-1]):
        c = c[:-1]
    if len(c) < 3:
        return None
    if signed_area(c) > 0:
        c = c[::-1]
    return np.ascontiguousarray(c)
