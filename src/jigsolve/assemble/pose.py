"""Each piece's rigid transform into the assembled picture.

A piece's four breakpoints are fitted by least squares (rotation and
translation, with a mirror for a back scan) to the corners of its cell on the
common grid, so every piece is placed against the same global grid and
errors cannot pile up along a row.  The grid pitch is the median side length
of the pieces.
"""

from __future__ import annotations

import numpy as np

from ..model import Piece


def fit_rigid(src: np.ndarray, dst: np.ndarray, mirror: bool = False) -> np.ndarray:
    """2 x 3 least-squares rigid motion (a reflection when ``mirror``) taking ``src`` points onto ``dst``."""
    a, b = src - src.mean(axis=0), dst - dst.mean(axis=0)
    u, _, vt = np.linalg.svd(a.T @ b)
    d = np.sign(np.linalg.det(vt.T @ u.T)) or 1.0
    want = -1.0 if mirror else 1.0
    D = np.diag([1.0, want * d])
    R = vt.T @ D @ u.T
    if np.linalg.det(R) * want < 0:  # guard: the wanted handedness
        R = vt.T @ np.diag([1.0, -want * d]) @ u.T
    t = dst.mean(axis=0) - R @ src.mean(axis=0)
    return np.hstack([R, t[:, None]])


def grid_pitch(pieces: list[Piece]) -> float:
    """Median side length (px) over all pieces: the assembled grid's cell size."""
    sides = [np.linalg.norm(np.diff(p.corners, axis=0, append=p.corners[:1]), axis=1) for p in pieces]
    return float(np.median(np.concatenate(sides))) if sides else 1.0


def cell_corners(row: int, col: int, pitch: float) -> np.ndarray:
    """Corners of a cell, counter-clockwise on screen from the top-left: TL, BL, BR, TR."""
    x0, y0 = col * pitch, row * pitch
    return np.array([[x0, y0], [x0, y0 + pitch], [x0 + pitch, y0 + pitch], [x0 + pitch, y0]])


def piece_transform(piece: Piece, row: int, col: int, orientation: int, pitch: float) -> np.ndarray:
    """Source pixels -> assembled picture for a piece placed at (row, col) with ``orientation``.

    With orientation o, front corner (o + k) % 4 sits at cell corner k.  For a
    back scan, front corner j is scanned corner (-j) % 4 (the mirror reverses
    the order).
    """
    front = [(orientation + k) % 4 for k in range(4)]
    scanned = [(-j) % 4 for j in front] if piece.back else front
    return fit_rigid(piece.corners[scanned], cell_corners(row, col, pitch), mirror=piece.back)
