"""Smoothing a noisy piece boundary (Burdea & Wolfson, II-B 3).

The paper smooths the boundary by the shortest polygonal path inside the
2-epsilon strip around it (Schwartz and Sharir).  :func:`shortest_path_in_strip`
computes it with the strip discretised as a chain of discs of radius epsilon
around the boundary samples: vertex i of the path lies in the disc around
boundary point i, and the total length is minimised, a convex problem (a sum
of norms over a product of discs) solved by accelerated projected gradient
descent (FISTA with restarts).  Consecutive discs overlap, so every segment
of the path stays inside the strip; and since every sample keeps a vertex
within epsilon, the path is also within Frechet distance epsilon of the
boundary.  That extra condition only matters at sharp convex corners: where
the unconstrained strip path cuts a right angle at distance sqrt(2) epsilon
from the corner, this one passes at epsilon, so a square of side L smooths to
perimeter 4 (L - sqrt(2) epsilon) instead of 4 (L - 2 epsilon), and corners,
the breakpoints of II-B 4, are kept sharper.  As the boundary is sampled densely
(about a pixel apart) this converges to the continuous taut string.  A taut
string hugs the inner edge of the strip on convex stretches and the outer
edge on concave ones; two mating sides are the same curve seen from opposite
sides, so both are pulled the same way and still mate.

:func:`gaussian_smooth` is the plain alternative (a circular Gaussian filter
on the coordinates); ``benchmarks/vision.py`` compares the two.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import gaussian_filter1d


def _path_length_and_grad(q: np.ndarray, closed: bool, delta: float) -> tuple[float, np.ndarray]:
    """The polygon's length, smoothed by ``delta`` where vertices meet, and its gradient."""
    d = (np.roll(q, -1, axis=0) - q) if closed else np.diff(q, axis=0)
    seg = np.sqrt((d * d).sum(axis=1) + delta * delta)
    u = d / seg[:, None]
    if closed:
        return float(seg.sum()), np.roll(u, 1, axis=0) - u
    g = np.zeros_like(q)
    g[:-1] -= u
    g[1:] += u
    return float(seg.sum()), g


def _project_to_strip(q: np.ndarray, b: np.ndarray, epsilon: float, closed: bool) -> np.ndarray:
    """Each vertex moved back into the disc of radius ``epsilon`` round its boundary point; open ends fixed."""
    o = q - b
    r = np.linalg.norm(o, axis=1)
    q = b + o * np.minimum(1.0, epsilon / np.maximum(r, 1e-12))[:, None]
    if not closed:
        q[0], q[-1] = b[0], b[-1]
    return q


def _fista(x: np.ndarray, length_and_grad, project, step: float, max_iter: int, tol: float) -> np.ndarray:
    """Accelerated projected gradient descent with backtracking and adaptive restart (O'Donoghue and
    Candes, 2015): from ``x``, until no vertex moves more than ``tol``."""
    fx, _ = length_and_grad(x)
    y, t = x.copy(), 1.0
    for _ in range(max_iter):
        fy, gy = length_and_grad(y)
        while True:
            x_new = project(y - step * gy)
            diff = x_new - y
            f_new, _ = length_and_grad(x_new)
            if f_new <= fy + (gy * diff).sum() + (diff * diff).sum() / (2 * step) + 1e-12:
                break
            step *= 0.5
        moved = float(np.abs(x_new - x).max())
        if f_new > fx:  # momentum overshot: restart from the last point
            y, t = x.copy(), 1.0
            continue
        t_new = 0.5 * (1 + np.sqrt(1 + 4 * t * t))
        y = x_new + ((t - 1) / t_new) * (x_new - x)
        x, fx, t = x_new, f_new, t_new
        step *= 1.1
        if moved < tol:
            break
    return x


def shortest_path_in_strip(points: np.ndarray, epsilon: float, closed: bool = True, max_iter: int = 3000,
                           tol: float = 1e-4) -> np.ndarray:
    """Shortest polygonal path inside the 2-epsilon strip around a boundary.

    Parameters
    ----------
    points : ndarray of shape (n, 2)
        Boundary samples, about one pixel apart (pixels).  For a closed
        boundary the first point is not repeated.
    epsilon : float
        Half-width of the strip, pixels (the paper's epsilon: the noise
        level of the boundary).
    closed : bool
        A closed boundary (a piece) or an open one whose two end points stay
        fixed.
    max_iter : int
        Iteration limit.
    tol : float
        Stop when no vertex moves more than this (pixels) in an iteration.

    Returns
    -------
    ndarray of shape (n, 2)
        The path's vertices, vertex i within ``epsilon`` of ``points[i]``.

    References
    ----------
    G. Burdea and H. Wolfson, "Solving jigsaw puzzles by a robot", IEEE Trans.
    Robotics and Automation 5(6), 1989, section II-B 3.
    """
    b = np.asarray(points, dtype=float)
    if b.ndim != 2 or b.shape[1] != 2 or len(b) < 3:
        raise ValueError(f"need at least 3 points of shape (n, 2), got {b.shape}")
    if not np.isfinite(b).all():
        raise ValueError("boundary points must be finite")
    if epsilon < 0:
        raise ValueError(f"epsilon must be >= 0, got {epsilon}")
    if epsilon == 0:
        return b.copy()
    spacing = float(np.median(np.linalg.norm(np.diff(b, axis=0), axis=1)))
    delta = 0.02 * max(spacing, 1e-9)  # keeps the length differentiable where vertices meet

    def length_and_grad(q: np.ndarray) -> tuple[float, np.ndarray]:
        return _path_length_and_grad(q, closed, delta)

    def project(q: np.ndarray) -> np.ndarray:
        return _project_to_strip(q, b, epsilon, closed)

    # FISTA with backtracking and adaptive restart (O'Donoghue and Candes, 2015).
    return _fista(b.copy(), length_and_grad, project, 0.25 * spacing, max_iter, tol)


def gaussian_smooth(points: np.ndarray, sigma: float, closed: bool = True) -> np.ndarray:
    """Gaussian filter of the coordinates along the boundary; ``sigma`` in samples.

    Parameters
    ----------
    points : ndarray (n, 2)
    sigma : float
        In samples; 0 leaves the points as they are.
    closed : bool
        Wrap round a closed boundary, else repeat the end points beyond the ends.

    Returns
    -------
    ndarray (n, 2)
    """
    p = np.asarray(points, dtype=float)
    if sigma <= 0:
        return p.copy()
    return gaussian_filter1d(p, sigma, axis=0, mode="wrap" if closed else "nearest")


def polyline_length(points: np.ndarray, closed: bool = True) -> float:
    """The length of a polyline (n, 2), closed or open."""
    p = np.asarray(points, dtype=float)
    d = np.diff(np.vstack([p, p[:1]]) if closed else p, axis=0)
    return float(np.linalg.norm(d, axis=1).sum())
