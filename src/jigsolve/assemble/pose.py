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
    return fit_rigid_many(np.asarray(src, float)[None], np.asarray(dst, float)[None], np.array([mirror]))[0]


def fit_rigid_many(src: np.ndarray, dst: np.ndarray, mirror: np.ndarray) -> np.ndarray:
    """:func:`fit_rigid` of many point sets at once (Kabsch: the SVD of each cross-covariance).

    Parameters
    ----------
    src, dst : ndarray (n, k, 2)
        n sets of k corresponding points, px.
    mirror : ndarray (n,) of bool
        Which sets want a reflection (a back scan) instead of a rotation.

    Returns
    -------
    ndarray (n, 2, 3)
        Each set's least-squares motion [R | t], dst ~ src R^T + t.
    """
    ms, md = src.mean(axis=1), dst.mean(axis=1)
    u, _, vt = np.linalg.svd(np.swapaxes(src - ms[:, None], 1, 2) @ (dst - md[:, None]))
    v, ut = np.swapaxes(vt, 1, 2), np.swapaxes(u, 1, 2)
    d = np.sign(np.linalg.det(v @ ut))
    d[d == 0] = 1.0
    want = np.where(mirror, -1.0, 1.0)
    D = np.zeros((len(src), 2, 2))
    D[:, 0, 0], D[:, 1, 1] = 1.0, want * d
    R = v @ D @ ut
    wrong = np.linalg.det(R) * want < 0   # guard: the wanted handedness
    if wrong.any():
        D[wrong, 1, 1] *= -1.0
        R[wrong] = v[wrong] @ D[wrong] @ ut[wrong]
    t = md - (R @ ms[:, :, None])[:, :, 0]
    return np.concatenate([R, t[:, :, None]], axis=2)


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
    # The grid's vertices (where four pieces meet) indexed once; each cell's four, in its corners' order.
    keys = {(r + dr, c + dc) for (r, c) in cells for dr, dc in ((0, 0), (1, 0), (1, 1), (0, 1))}
    index = {k: i for i, k in enumerate(sorted(keys))}
    at = np.array([[index[(r + dr, c + dc)] for dr, dc in ((0, 0), (1, 0), (1, 1), (0, 1))] for (r, c) in cells],
                  int).reshape(-1, 4)
    vertex = np.array([(c * px, r * py) for r, c in sorted(keys)], float).reshape(-1, 2)
    ids = [pid for pid, _ in cells.values()]
    src = np.array([corner_of[pid] for pid in ids], float).reshape(-1, 4, 2)
    back = np.array([pieces[pid].back for pid in ids], bool)
    count = np.bincount(at.ravel(), minlength=len(vertex))[:, None]
    for _ in range(max(1, iterations)):
        T = fit_rigid_many(src, vertex[at], back)
        mapped = src @ np.swapaxes(T[:, :, :2], 1, 2) + T[:, None, :, 2]
        sums = np.zeros_like(vertex)
        np.add.at(sums, at.ravel(), mapped.reshape(-1, 2))
        vertex = sums / np.maximum(count, 1)
    transforms = dict(zip(ids, T))
    return {pid: with_scale(T, pieces[pid]) for pid, T in transforms.items()}
