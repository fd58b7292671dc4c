"""Each piece's rigid transform into the assembled picture (with its photo's scale, see ``Piece.scale``).

A piece's four breakpoints are fitted by least squares (rotation and
translation, with a mirror for a back scan) to the vertices of the grid it
sits in, and the vertices to the pieces' corners that meet there, so every
piece is placed against one common grid and errors cannot pile up along a row.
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


def common_corners(piece: Piece) -> np.ndarray:
    """The piece's breakpoints scaled about its centroid by ``piece.scale``: its corners at the common scale."""
    c = np.asarray(piece.centroid)
    return c + piece.scale * (np.asarray(piece.corners, float) - c)


def with_scale(T: np.ndarray, piece: Piece) -> np.ndarray:
    """A 2 x 3 transform fitted to :func:`common_corners`, made to take the piece's source pixels instead."""
    if piece.scale == 1.0:
        return T
    c = np.asarray(piece.centroid)
    A = T[:, :2] * piece.scale
    return np.hstack([A, (T[:, :2] @ c - A @ c + T[:, 2])[:, None]])


def grid_pitch(pieces: list[Piece]) -> float:
    """Median side length (px, common scale) over all pieces: the assembled grid's cell size."""
    sides = [np.linalg.norm(np.diff(q, axis=0, append=q[:1]), axis=1) for q in map(common_corners, pieces)]
    return float(np.median(np.concatenate(sides))) if sides else 1.0


def fit_poses(cells: dict[tuple[int, int], tuple[int, int]], pieces: dict[int, Piece], pitch: float,
              iterations: int = 10) -> dict[int, np.ndarray]:
    """Transforms of all placed pieces, fitted by least squares over their neighbours.

    Unknowns are the grid's vertices (where four pieces meet) and each piece's
    rigid motion.  Starting from the nominal square grid, alternate: fit each
    piece's corners to its cell's current vertices; move each vertex to the mean
    of the corners mapped onto it.  Neighbours thus agree where they meet, and
    the picture follows the real, jittered cut instead of a square grid.

    Parameters
    ----------
    cells : dict
        (row, col) -> (piece, orientation).
    pieces : dict
        piece id -> Piece.
    pitch : float
        A grid cell's side in the assembled picture, px.
    iterations : int

    Returns
    -------
    dict
        piece id -> 2 x 3 transform from its source pixels into the assembled picture.
    """
    corner_of = {}
    for (_r, _c), (pid, o) in cells.items():
        p = pieces[pid]
        front = [(o + k) % 4 for k in range(4)]
        corner_of[pid] = common_corners(p)[[(-j) % 4 for j in front] if p.back else front]
    # Start from a grid with the pieces' own width and height: pieces need not be square, and
    # a square start would leave a symmetric gap that the averaging below cannot close.
    widths = [np.linalg.norm(q[3] - q[0]) for q in corner_of.values()] + \
        [np.linalg.norm(q[2] - q[1]) for q in corner_of.values()]
    heights = [np.linalg.norm(q[1] - q[0]) for q in corner_of.values()] + \
        [np.linalg.norm(q[2] - q[3]) for q in corner_of.values()]
    px, py = (float(np.median(widths)), float(np.median(heights))) if corner_of else (pitch, pitch)
    vertex = {}
    for (r, c) in cells:
        for (dr, dc) in ((0, 0), (1, 0), (1, 1), (0, 1)):
            vertex[(r + dr, c + dc)] = np.array([(c + dc) * px, (r + dr) * py], float)
    keys = {(r, c): [(r, c), (r + 1, c), (r + 1, c + 1), (r, c + 1)] for (r, c) in cells}
    transforms = {}
    for _ in range(max(1, iterations)):
        for cell, (pid, _) in cells.items():
            dst = np.array([vertex[k] for k in keys[cell]])
            transforms[pid] = fit_rigid(corner_of[pid], dst, mirror=pieces[pid].back)
        sums: dict = {}
        for cell, (pid, _) in cells.items():
            T = transforms[pid]
            mapped = corner_of[pid] @ T[:, :2].T + T[:, 2]
            for k, v in zip(keys[cell], mapped):
                acc = sums.setdefault(k, [np.zeros(2), 0])
                acc[0] += v
                acc[1] += 1
        vertex = {k: s / n for k, (s, n) in sums.items()}
    return {pid: with_scale(T, pieces[pid]) for pid, T in transforms.items()}
