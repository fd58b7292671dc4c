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
    S, (W, H) = canvas_transform(pieces, placements, pitch, max_side)
    canvas = np.full((H, W, 3), 255, np.uint8)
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


def canvas_transform(pieces: dict[int, Piece], placements: list[Placement], pitch: float,
                     max_side: int = 3000) -> tuple[np.ndarray, tuple[int, int]]:
    """Where :func:`render_assembled` draws: the map from the placements' frame to its canvas, and its size.

    Parameters
    ----------
    pieces : dict
        piece id -> Piece.
    placements : list of Placement
    pitch : float
        A grid cell's side, px of the transforms (the canvas has a margin of 5 % of it).
    max_side : int
        The canvas's longer side at most, px.

    Returns
    -------
    S : ndarray (2, 3)
        Affine map from the transforms' picture to canvas pixels (a scale and a shift).
    size : (int, int)
        The canvas's width and height, px.
    """
    # The canvas spans every placed outline (pieces need not be square, a wrong frame may stick out).
    pts = [p.outline @ pl.transform[:, :2].T + pl.transform[:, 2] for pl in placements
           if (p := pieces[pl.piece]).outline is not None]
    allp = np.concatenate(pts) if pts else np.zeros((1, 2))
    lo = allp.min(axis=0) - 0.05 * pitch
    hi = allp.max(axis=0) + 0.05 * pitch
    scale = min(1.0, max_side / float(max(hi - lo)))
    W, H = (int(np.ceil(v * scale)) for v in (hi - lo))
    return np.array([[scale, 0, -lo[0] * scale], [0, scale, -lo[1] * scale]]), (W, H)


def draw_assembly_map(image: np.ndarray, labels: list[tuple], max_side: int = 2000) -> np.ndarray:
    """A scan with each piece labelled by its target cell and turn, so a person can put it together.

    Parameters
    ----------
    image : ndarray (h, w, 3) uint8
        The scan.
    labels : list of (Piece, str) or (Piece, str, (r, g, b))
        Each piece on it with its label (row, column and turn), and its outline's colour (its puzzle's, when
        several are mixed; magenta when none is given).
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
    for p, text, *colour in labels:
        if p.outline is not None:
            cv2.polylines(img, [np.round(p.outline * scale * 16).astype(np.int32)], True,
                          tuple(colour[0]) if colour else (255, 0, 255), 2 if not colour else 3, cv2.LINE_AA, shift=4)
        cx, cy = (np.array(p.centroid) * scale).astype(int)
        for k, line in enumerate(text.split("\n")):
            org = (cx - int(40 * font), cy + int(k * 28 * font))
            cv2.putText(img, line, org, cv2.FONT_HERSHEY_SIMPLEX, font, (0, 0, 0), 4, cv2.LINE_AA)
            cv2.putText(img, line, org, cv2.FONT_HERSHEY_SIMPLEX, font, (255, 255, 0), 2, cv2.LINE_AA)
    return img


def render_clusters(pieces: dict[int, Piece], puzzles: list, images: dict[str, np.ndarray], pitch,
                    max_side: int = 3000, gap: int = 40) -> np.ndarray:
    """Several assembled puzzles (clusters of a frame-free assembly) on one sheet, at one scale, each numbered.

    Parameters
    ----------
    pieces : dict
        piece id -> Piece.
    puzzles : list of PuzzleSolution
        Largest first; a sheet of one puzzle is :func:`render_assembled`'s picture.
    images : dict
        source path -> RGB scan.
    pitch : float or list of float
        A grid cell's side, px of the transforms: one for all, or each puzzle's (mixed puzzles scanned at
        other scales).
    max_side : int
        The largest puzzle's longer side at most, px; the sheet is at most this wide (or the widest puzzle).
    gap : int
        White space between puzzles, px.

    Returns
    -------
    ndarray (H, W, 3) uint8
        RGB on white; puzzle k (from 1) labelled k at its top-left.
    """
    pitches = list(pitch) if isinstance(pitch, (list, tuple)) else [pitch] * len(puzzles)
    if len(puzzles) == 1:
        pz = puzzles[0]
        return render_assembled(pieces, list(pz.placements), images, pz.rows, pz.cols, pitches[0], max_side)
    big = max(max(pz.rows, pz.cols) for pz in puzzles)
    pics = [render_assembled(pieces, list(pz.placements), images, pz.rows, pz.cols, pt,
                             max(120, int(max_side * max(pz.rows, pz.cols) / big))) for pz, pt in zip(puzzles, pitches)]
    width = max(max(p.shape[1] for p in pics), min(max_side, sum(p.shape[1] + gap for p in pics))) + 2 * gap
    spots, x, y, shelf = [], gap, gap, 0
    for p in pics:
        if x + p.shape[1] + gap > width and x > gap:
            x, y, shelf = gap, y + shelf + gap, 0
        spots.append((x, y))
        x, shelf = x + p.shape[1] + gap, max(shelf, p.shape[0])
    sheet = np.full((y + shelf + gap, width, 3), 255, np.uint8)
    for k, (p, (u, v)) in enumerate(zip(pics, spots)):
        sheet[v: v + p.shape[0], u: u + p.shape[1]] = p
        cv2.putText(sheet, str(k + 1), (u, max(v - 8, 20)), cv2.FONT_HERSHEY_SIMPLEX, 0.9, (200, 0, 200), 2,
                    cv2.LINE_AA)
    return sheet
