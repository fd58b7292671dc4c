"""Pictures of a solution: the assembled puzzle and a map of where each piece goes."""

from __future__ import annotations

import cv2
import numpy as np

from ..model import Piece, Placement
from ..vision.image import fit_within


def render_assembled(pieces: dict[int, Piece], placements: list[Placement], images: dict[str, np.ndarray],
                     rows: int, cols: int, pitch: float, max_side: int = 3000) -> np.ndarray:
    """The assembled puzzle drawn from every piece's scanned pixels.

    Parameters
    ----------
    pieces : dict
        piece id -> Piece (with its outline).
    placements : list of Placement
    images : dict
        source path -> RGB scan.
    rows, cols : int
    pitch : float
        A grid cell's side, px of the transforms.
    max_side : int
        The picture's longer side at most, px.

    Returns
    -------
    ndarray (H, W, 3) uint8
        RGB on white.
    """
    # The canvas spans every placed outline (pieces need not be square, a wrong frame may stick out).
    pts = [p.outline @ pl.transform[:, :2].T + pl.transform[:, 2] for pl in placements
           if (p := pieces[pl.piece]).outline is not None]
    allp = np.concatenate(pts) if pts else np.zeros((1, 2))
    lo = allp.min(axis=0) - 0.05 * pitch
    hi = allp.max(axis=0) + 0.05 * pitch
    scale = min(1.0, max_side / float(max(hi - lo)))
    W, H = (int(np.ceil(v * scale)) for v in (hi - lo))
    canvas = np.full((H, W, 3), 255, np.uint8)
    S = np.array([[scale, 0, -lo[0] * scale], [0, scale, -lo[1] * scale]])
    for pl in placements:
        p = pieces[pl.piece]
        img = images.get(p.source)
        if img is None or p.outline is None:
            continue
        x0, y0 = np.floor(p.outline.min(axis=0)).astype(int) - 2
        x1, y1 = np.ceil(p.outline.max(axis=0)).astype(int) + 3
        x0, y0 = max(x0, 0), max(y0, 0)
        x1, y1 = min(x1, img.shape[1]), min(y1, img.shape[0])
        crop = img[y0:y1, x0:x1]
        mask = np.zeros(crop.shape[:2], np.uint8)
        cv2.fillPoly(mask, [np.round((p.outline - (x0, y0)) * 16).astype(np.int32)], 255, cv2.LINE_AA, shift=4)
        T = np.vstack([pl.transform, [0, 0, 1]])
        M = (np.vstack([S, [0, 0, 1]]) @ T @ np.array([[1, 0, x0], [0, 1, y0], [0, 0, 1]]))[:2]
        # Warp only into the piece's own box on the canvas.
        box = np.array([[0, 0], [crop.shape[1], 0], [0, crop.shape[0]], [crop.shape[1], crop.shape[0]]], float)
        dst = box @ M[:, :2].T + M[:, 2]
        u0, v0 = np.maximum(np.floor(dst.min(axis=0)).astype(int) - 1, 0)
        u1, v1 = np.minimum(np.ceil(dst.max(axis=0)).astype(int) + 2, [W, H])
        if u1 <= u0 or v1 <= v0:
            continue
        Mb = M.copy()
        Mb[:, 2] -= (u0, v0)
        size = (int(u1 - u0), int(v1 - v0))
        warped = cv2.warpAffine(crop, Mb, size, flags=cv2.INTER_LINEAR, borderValue=(0, 0, 0))
        a = cv2.warpAffine(mask, Mb, size, flags=cv2.INTER_LINEAR).astype(np.float32)[..., None] / 255.0
        region = canvas[v0:v1, u0:u1]
        region[:] = (region * (1 - a) + warped * a).astype(np.uint8)
    return canvas


def draw_assembly_map(image: np.ndarray, labels: list[tuple[Piece, str]], max_side: int = 2000) -> np.ndarray:
    """A scan with each piece labelled by its target cell and turn, so a person can put it together.

    Parameters
    ----------
    image : ndarray (h, w, 3) uint8
        The scan.
    labels : list of (Piece, str)
        Each piece on it with its label (row, column and turn).
    max_side : int
        The image's longer side at most, px.

    Returns
    -------
    ndarray uint8
        RGB.
    """
    img, scale = fit_within(image, max_side)
    img = np.ascontiguousarray(img)
    font = max(0.45, 0.8 * scale * max(1.0, min(image.shape[:2]) / 1500))
    for p, text in labels:
        if p.outline is not None:
            cv2.polylines(img, [np.round(p.outline * scale * 16).astype(np.int32)], True, (255, 0, 255), 2,
                          cv2.LINE_AA, shift=4)
        cx, cy = (np.array(p.centroid) * scale).astype(int)
        for k, line in enumerate(text.split("\n")):
            org = (cx - int(40 * font), cy + int(k * 28 * font))
            cv2.putText(img, line, org, cv2.FONT_HERSHEY_SIMPLEX, font, (0, 0, 0), 4, cv2.LINE_AA)
            cv2.putText(img, line, org, cv2.FONT_HERSHEY_SIMPLEX, font, (255, 255, 0), 2, cv2.LINE_AA)
    return img
