"""Least-squares score of a pair of sides (Burdea & Wolfson, II-B 7).

For sides u (n points) and v (m >= n points), both sampled at the same
arclength spacing, the score is the least over shifts d = 0..m-n and rigid
motions E of sum_j |E u_j - v'_(j+d)|^2, where v' is v traversed backwards:
two mating sides run in opposite directions along their common cut.  For a
fixed shift the best E is the 2-D Procrustes solution in closed form (no SVD):
with both windows centred, the rotation angle is atan2(S, C) where
C = sum p.q and S = sum p x q, and the residual is
sum |p|^2 + sum |q|^2 - 2 sqrt(C^2 + S^2).

Scores are reported as the RMS residual divided by the sides' mean length, a
dimensionless number that compares across scan resolutions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..vision.smooth import polyline_length


@dataclass(frozen=True)
class PairScore:
    """Best fit of side u onto side v.

    ``rotation`` (radians, clockwise on screen) and ``translation`` (px)
    form E, mapping u's frame onto v's: E(x) = R x + t.
    """

    score: float          # RMS residual / mean side length
    rms_px: float         # RMS residual, pixels
    shift: int            # samples of v skipped before u's first point
    rotation: float
    translation: tuple[float, float]

    def matrix(self) -> np.ndarray:
        """The rigid motion taking the first side onto the second.

        Returns
        -------
        ndarray
            (2, 3) affine matrix ``[[cos, -sin, tx], [sin, cos, ty]]``, pixels.
        """
        c, s = np.cos(self.rotation), np.sin(self.rotation)
        return np.array([[c, -s, self.translation[0]], [s, c, self.translation[1]]])


def check_side(points: np.ndarray, name: str, min_points: int = 4) -> np.ndarray:
    """``points`` as a float (n, 2) array; ValueError naming the side when too short or not finite."""
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"{name}: side points must have shape (n, 2), got {p.shape}")
    if len(p) < min_points:
        raise ValueError(f"{name}: side has {len(p)} points, need at least {min_points}")
    if not np.isfinite(p).all():
        raise ValueError(f"{name}: side points contain NaN or infinity")
    return p


def procrustes_2d(p: np.ndarray, q: np.ndarray) -> tuple[float, float, np.ndarray]:
    """Best rotation and translation taking points ``p`` onto ``q`` (same length).

    Parameters
    ----------
    p, q : ndarray (n, 2)
        Corresponding points.

    Returns
    -------
    (rss, angle, translation) : (float, float, ndarray (2,))
        Residual sum of squares, rotation in radians, translation.
    """
    pc, qc = p.mean(axis=0), q.mean(axis=0)
    a, b = p - pc, q - qc
    C = float((a * b).sum())
    S = float((a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]).sum())
    theta = float(np.arctan2(S, C))
    rss = float((a * a).sum() + (b * b).sum() - 2.0 * np.hypot(C, S))
    R = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    return max(rss, 0.0), theta, qc - R @ pc


def side_score(u: np.ndarray, v: np.ndarray, slack: int = 0, name_u: str = "side u",
               name_v: str = "side v") -> PairScore:
    """Score of side ``u`` against side ``v`` as mating sides.

    Parameters
    ----------
    u, v : ndarray of shape (n, 2) and (m, 2)
        Sample points at equal arclength (the same spacing for both), each
        side in its own piece's frame, pixels.  The shorter is slid along the
        longer.
    slack : int
        Samples left out at each end of the shorter side, which may then slide
        by up to 2 * slack more: the breakpoints carry error, so the matching
        portion of two sides is not known exactly.
    name_u, name_v : str
        Names for error messages.

    Returns
    -------
    PairScore
        For u mapped onto v (when u is the longer, the roles are swapped and
        the motion inverted, so the result always maps u's frame onto v's).
    """
    u = check_side(u, name_u)
    v = check_side(v, name_v)
    if len(u) > len(v):
        r = side_score(v, u, slack, name_v, name_u)
        inv = np.linalg.inv(np.vstack([r.matrix(), [0, 0, 1]]))[:2]
        return PairScore(r.score, r.rms_px, r.shift, float(np.arctan2(inv[1, 0], inv[0, 0])),
                         (float(inv[0, 2]), float(inv[1, 2])))
    if len(u) - 2 * slack < 4:
        raise ValueError(f"{name_u}: slack {slack} leaves fewer than 4 points")
    v_rev = v[::-1]
    core = u[slack: len(u) - slack]
    n = len(core)
    best = None
    for d in range(0, len(v_rev) - n + 1):
        rss, theta, t = procrustes_2d(core, v_rev[d: d + n])
        if best is None or rss < best[0]:
            best = (rss, d, theta, t)
    rss, d, theta, t = best
    length = 0.5 * (polyline_length(u, closed=False) + polyline_length(v, closed=False))
    rms = float(np.sqrt(rss / n))
    return PairScore(rms / max(length, 1e-12), rms, int(d), theta, (float(t[0]), float(t[1])))
