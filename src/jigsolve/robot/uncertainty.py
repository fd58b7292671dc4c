"""Uncertainty along a chain of assembled pieces (Burdea & Wolfson, appendix, A6-A8).

Each piece k of a chain is placed relative to the one before it with a small
rotation error d_theta_k (about the joint point q_k, where it meets the
previous piece) and a translation error d_t_k.  To first order the error of a
point p of the last piece is

    d_p = sum_k ( d_t_k + d_theta_k * J (p - q_k) ),   J = [[0, -1], [1, 0]],

so a rotation error early in the chain swings everything after it by its lever
arm.  This module gives the worst-case bound for errors within +-eps, the
covariance for independent Gaussian errors, and a Monte Carlo of the exact
(not linearised) compounding to check both.  Lengths in mm, angles in radians.
"""

from __future__ import annotations

from typing import Any

import numpy as np

J = np.array([[0.0, -1.0], [1.0, 0.0]])


def _rot(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s], [s, c]])


def worst_case_bound(joints: np.ndarray, point: np.ndarray, eps_t: float, eps_theta: float) -> float:
    """Largest error (mm) of ``point`` when every link's translation error is within ``eps_t`` (mm, each
    axis) and its rotation error within ``eps_theta`` (rad): sum of eps_t sqrt(2) + eps_theta |p - q_k|.

    Parameters
    ----------
    joints : ndarray (n, 2)
        The joint points q_k, mm, in assembly order.
    point : ndarray (2,)
        A point of the last piece, mm.
    """
    q = np.asarray(joints, float)
    arms = np.linalg.norm(np.asarray(point, float) - q, axis=1)
    return float(len(q) * eps_t * np.sqrt(2) + eps_theta * arms.sum())


def covariance(joints: np.ndarray, point: np.ndarray, sigma_t: float, sigma_theta: float) -> np.ndarray:
    """First-order covariance (mm^2, 2 x 2) of ``point`` for independent Gaussian link errors."""
    q = np.asarray(joints, float)
    cov = np.zeros((2, 2))
    for qk in q:
        arm = J @ (np.asarray(point, float) - qk)
        cov += sigma_t ** 2 * np.eye(2) + sigma_theta ** 2 * np.outer(arm, arm)
    return cov


def monte_carlo(joints: np.ndarray, point: np.ndarray, sigma_t: float, sigma_theta: float, n: int = 20000,
                seed: int = 0, uniform: bool = False) -> np.ndarray:
    """Errors (n, 2) of ``point`` from the exact compounding of random rigid link errors.

    Link k's error is applied as a rotation about its joint q_k (as moved by
    the errors before it) followed by a translation.  With ``uniform`` the
    errors are uniform within +-sigma (for checking the worst-case bound),
    else Gaussian.
    """
    rng = np.random.default_rng(seed)
    q = np.asarray(joints, float)
    out = np.empty((n, 2))
    draw = (lambda size, s: rng.uniform(-s, s, size)) if uniform else (lambda size, s: rng.normal(0, s, size))
    dth: Any = draw((n, len(q)), sigma_theta)
    dt: Any = draw((n, len(q), 2), sigma_t)
    for i in range(n):
        R, t = np.eye(2), np.zeros(2)       # accumulated error motion x -> R x + t
        for k, qk in enumerate(q):
            qm = R @ qk + t                  # where the joint now is
            Rk = _rot(dth[i, k])
            R, t = Rk @ R, Rk @ (t - qm) + qm + dt[i, k]
        out[i] = R @ point + t - point
    return out


def fourth_piece_misfit(cell_mm: float, eps_t: float, eps_theta: float) -> float:
    """Worst-case misalignment (mm) between the two pieces a 2 x 2 block's fourth piece must mate at once.

    Pieces P2 (right of P1) and P3 (below P1) are placed from P1 independently;
    the fourth goes into the corner between them.  Its two mating sides are
    where P2's and P3's lower-right corners should coincide, at (cell, cell)
    from P1's, so their relative error is bounded by the two single-link bounds
    at that point.  Fig. 15's strategy is planned with this bound against the
    clearance.
    """
    corner = np.array([cell_mm, cell_mm])
    b2 = worst_case_bound(np.array([[cell_mm, 0.0]]), corner, eps_t, eps_theta)
    b3 = worst_case_bound(np.array([[0.0, cell_mm]]), corner, eps_t, eps_theta)
    return b2 + b3
