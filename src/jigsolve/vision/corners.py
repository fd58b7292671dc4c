"""The four breakpoints (corners) of a piece (Burdea & Wolfson, II-B 4).

Candidates are the sharp convex turns of the boundary (the turning angle over
an arc of a few percent of the piece size); every choice of four candidates
in boundary order is scored by how well it forms a rectangle that spans the
piece (right angles, equal opposite sides, large area), how close each
turn is to a right angle and how closely each side's ends run along its
chord (a corner put on a blank's mouth, which turns as sharply as a true
corner on wavy pieces, starts the next side across the piece); the best is refined by intersecting straight-line
fits to the boundary on either side of each corner, which also finds the
corner of a rounded, worn one.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np

from .contour import signed_area
from ..config import check_numbers


@dataclass(frozen=True)
class CornerConfig:
    """Parameters of breakpoint finding; lengths as fractions of the piece size sqrt(area)."""

    arm: float = 0.07              # arc on either side over which a turn is measured
    max_turn_angle: float = 150.0  # candidates turn sharper than this interior angle, degrees
    max_candidates: int = 14
    fit_from: float = 0.02         # straight-line fits to either side of a corner, from ...
    fit_to: float = 0.07           # ... to this arc distance from it
    max_refine_shift: float = 0.06  # a refined corner may move this far, else the candidate stays
    weight_rect: float = 3.0       # weight of the quadrilateral's squared angle error (radians^2)
    weight_turn: float = 0.3       # weight of the corners' own squared turn error (radians^2)
    weight_sides: float = 1.0      # weight of unequal opposite sides
    max_angle_error: float = 25.0  # worst quadrilateral angle accepted, degrees
    max_aspect: float = 2.0        # longest over shortest pair of opposite sides
    weight_straight: float = 0.3   # bonus per side that runs straight between its corners (a frame side)
    straight_deviation: float = 0.04  # ... farthest from its chord as a fraction of the chord
    round_arm: float = 0.3         # where no four sharp turns make a rectangle: turns over this longer arc,
    round_max_angle: float = 135.0  # ... sharper than this, are candidates too (a puzzle's rounded corners),
    round_fit_from: float = 0.25   # ... placed where the lines fitted from this arc distance ...
    round_fit_to: float = 0.45     # ... to this one meet; such pieces are frame pieces with a puzzle's corner,
    round_weight_straight: float = 0.6  # ... so their straight sides weigh more (they may be trapezoids)
    weight_ends: float = 30.0      # weight of each side's ends straying from its chord (squared, in chords):
    end_fraction: float = 0.08     # ... its first and last this fraction of boundary run along the chord
    end_free: float = 0.04         # ... within this fraction of the chord for free; a corner on a blank's mouth
    #                                or a tab's shoulder starts its sides across it (shining-500, owl-300)

    def __post_init__(self) -> None:
        check_numbers(self, at_least_one=("max_candidates",), positive=("arm", "max_aspect"))


@dataclass(frozen=True, eq=False)
class Breakpoints:
    """Four corners: indices into the boundary and refined positions (counter-clockwise on screen)."""

    index: np.ndarray   # (4,) int, boundary samples where the sides are split
    points: np.ndarray  # (4, 2) refined corner positions, pixels
    score: float
    worst_angle_error: float  # degrees, of the quadrilateral
    rounding: tuple = (0.0, 0.0, 0.0, 0.0)  # px of boundary each corner's rounding takes from its two sides


def interior_angles(points: np.ndarray, arm: int) -> tuple[np.ndarray, np.ndarray]:
    """Angle (radians) between the arms to the samples ``arm`` before and after each sample of a
    closed boundary, and whether the turn there is convex."""
    a = np.roll(points, arm, axis=0) - points
    b = np.roll(points, -arm, axis=0) - points
    cos = (a * b).sum(axis=1) / np.maximum(np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1), 1e-12)
    ang = np.arccos(np.clip(cos, -1.0, 1.0))
    back = points - np.roll(points, arm, axis=0)
    cross = back[:, 0] * b[:, 1] - back[:, 1] * b[:, 0]
    convex = np.sign(cross) == np.sign(signed_area(points))
    return ang, convex


def corner_candidates(points: np.ndarray, arm: int, max_angle: float, max_count: int) -> np.ndarray:
    """Indices of sharp convex turns, one per neighbourhood of ``arm`` samples, sharpest first."""
    ang, convex = interior_angles(points, arm)
    ok = convex & (ang < np.radians(max_angle))
    n = len(points)
    order = np.argsort(ang)
    taken = np.zeros(n, bool)
    out: list = []
    for i in order[ok[order]]:
        if taken[i]:
            continue
        out.append(i)
        taken[np.arange(i - arm, i + arm + 1) % n] = True
        if len(out) >= max_count:
            break
    return np.sort(np.array(out, dtype=int))


def _quad_terms(q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For quadrilaterals q (m, 4, 2): interior angles (m, 4), side lengths (m, 4), |area| (m,)."""
    e = np.roll(q, -1, axis=1) - q
    lengths = np.linalg.norm(e, axis=2)
    prev = -np.roll(e, 1, axis=1)
    cos = (e * prev).sum(axis=2) / np.maximum(lengths * np.roll(lengths, 1, axis=1), 1e-12)
    angles = np.arccos(np.clip(cos, -1, 1))
    x, y = q[..., 0], q[..., 1]
    area = 0.5 * np.abs((x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y).sum(axis=1))
    return angles, lengths, area


def _fit_line(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Total least squares line: (centroid, unit direction)."""
    c = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - c, full_matrices=False)
    return c, vt[0]


def _intersect(c1, d1, c2, d2) -> np.ndarray | None:
    m = np.array([d1, -d2]).T
    if abs(np.linalg.det(m)) < 1e-6:
        return None
    s = np.linalg.solve(m, c2 - c1)
    return c1 + s[0] * d1


def refine_corner(points: np.ndarray, i: int, size: float, spacing: float, cfg: CornerConfig,
                  rounded: bool = False) -> np.ndarray:
    """Intersection of straight-line fits to the boundary just before and just after sample ``i``.

    Parameters
    ----------
    points : ndarray (n, 2)
        The closed boundary, px.
    i : int
        The corner candidate's sample.
    size : float
        The piece's size, sqrt(area), px.
    spacing : float
        The boundary's sample spacing, px.
    cfg : CornerConfig
    rounded : bool
        The candidate is a rounded corner: the lines are fitted farther out,
        beyond the rounding, and the corner may lie farther off the boundary.

    Returns
    -------
    ndarray (2,)
        The corner, px; the sample itself when the fits do not meet nearby.
    """
    n = len(points)
    lo, hi, shift = ((cfg.round_fit_from, cfg.round_fit_to, 0.6 * cfg.round_fit_from) if rounded
                     else (cfg.fit_from, cfg.fit_to, cfg.max_refine_shift))
    a, b = int(round(lo * size / spacing)), int(round(hi * size / spacing))
    if b - a < 3:
        return points[i]
    before = points[(i - np.arange(a, b)) % n]
    after = points[(i + np.arange(a, b)) % n]
    x = _intersect(*_fit_line(before), *_fit_line(after))
    if x is None or np.linalg.norm(x - points[i]) > shift * size:
        return points[i]
    return x


def _straight_pairs(p: np.ndarray, cand: np.ndarray, max_dev: float, min_chord: float = 0.0,
                    max_arc: float = 0.45, trim: np.ndarray | None = None) -> np.ndarray:
    """(k, k) bool: the boundary from candidate a to candidate b (in boundary order) stays within
    ``max_dev`` of its chord's length from the chord.  Only chords of at least ``min_chord`` px over at
    most ``max_arc`` of the boundary are tested: no side of a piece is shorter or longer.  ``trim``: samples
    left out next to each candidate (a rounded corner's arc)."""
    n, k = len(p), len(cand)
    t = np.zeros(k, int) if trim is None else np.asarray(trim, int)
    i = (cand + t) % n
    j = (cand - t) % n
    span = (j[None, :] - i[:, None]) % n                          # (k, k) samples from a to b
    chord = p[j][None, :, :] - p[i][:, None, :]
    length = np.sqrt((chord * chord).sum(axis=2))
    tested = ((span <= max_arc * n) & (span >= 3) & ~np.eye(k, dtype=bool)
              & ((cand[None, :] - cand[:, None]) % n >= t[:, None] + t[None, :]) & (length >= max(min_chord, 1e-9)))
    out = np.zeros((k, k), bool)
    a, b = np.nonzero(tested)
    if not len(a):
        return out
    steps = np.arange(int(span[a, b].max()) + 1)
    seg = p[(i[a, None] + steps) % n] - p[i[a]][:, None, :]       # (pairs, steps, 2), past the span masked below
    L = length[a, b]
    dev = np.abs(seg[..., 0] * (-chord[a, b, 1] / L)[:, None] + seg[..., 1] * (chord[a, b, 0] / L)[:, None])
    dev[steps[None, :] > span[a, b][:, None]] = 0.0
    out[a, b] = dev.max(axis=1) <= max_dev * L
    return out


def _end_deviation(p: np.ndarray, cand: np.ndarray, trim: np.ndarray, fraction: float, count: int = 6) -> np.ndarray:
    """(k, k): how far the first and last ``fraction`` of the boundary from candidate a to candidate b (in
    boundary order) strays from the chord a-b, in chords; inf for a pair that spans nothing."""
    n = len(p)
    i = (cand + trim) % n
    j = (cand - trim) % n
    span = (j[None, :] - i[:, None]) % n                       # (k, k) samples from a to b
    f = np.linspace(0.0, fraction, count)
    steps = np.round(span[..., None] * f).astype(int)          # (k, k, count)
    idx = np.concatenate([i[:, None, None] + steps, j[None, :, None] - steps], axis=2) % n
    a, b = p[i][:, None, :], p[j][None, :, :]
    chord = b - a
    length = np.linalg.norm(chord, axis=2)
    normal = np.stack([-chord[..., 1], chord[..., 0]], axis=2) / np.maximum(length, 1e-9)[..., None]
    dev = np.abs(((p[idx] - a[:, :, None, :]) * normal[:, :, None, :]).sum(axis=3)).max(axis=2)
    out = dev / np.maximum(length, 1e-9)
    out[(span < 8) | (length < 1e-9)] = np.inf
    return out


def find_breakpoints(points: np.ndarray, cfg: CornerConfig = CornerConfig()) -> Breakpoints:
    """The four corners of a piece boundary.

    Parameters
    ----------
    points : ndarray of shape (n, 2)
        Closed boundary, counter-clockwise on screen, samples equally spaced.
    cfg : CornerConfig

    Returns
    -------
    Breakpoints

    Raises
    ------
    ValueError
        When no four candidates form an acceptable rectangle; the message says why.
    """
    return ranked_breakpoints(points, cfg, 1)[0]


def ranked_breakpoints(points: np.ndarray, cfg: CornerConfig = CornerConfig(), top: int = 8) -> list[Breakpoints]:
    """The ``top`` best choices of four corners, best first (:func:`find_breakpoints` takes the first).

    The rectangle score prefers right angles; on pieces cut as trapezoids
    (tart-324) a blank's shoulder can beat a true corner, and the right choice
    is then among the next ones, which the assembly stage tries on pieces
    whose sides match nothing (:mod:`jigsolve.assemble.breakpoints`).  Where
    no four sharp turns make a rectangle, turns over a longer arc join the
    candidates: the rounded outer corners of a puzzle (shining-500).

    Parameters
    ----------
    points : ndarray (n, 2)
        Closed boundary, counter-clockwise on screen, samples equally spaced.
    cfg : CornerConfig
    top : int
        How many choices at most.

    Returns
    -------
    list of Breakpoints

    Raises
    ------
    ValueError
        When not even one choice is acceptable; the message says why.
    """
    p = np.asarray(points, float)
    spacing = float(np.linalg.norm(np.diff(p, axis=0), axis=1).mean())
    size = float(np.sqrt(abs(signed_area(p))))
    arm = max(2, int(round(cfg.arm * size / spacing)))
    cand = corner_candidates(p, arm, cfg.max_turn_angle, cfg.max_candidates)
    ang, _ = interior_angles(p, arm)
    try:
        return _ranked(p, cand, ang, np.zeros(len(cand), bool), size, spacing, cfg, top)
    except ValueError as sharp_error:
        long_arm = max(arm + 1, int(round(cfg.round_arm * size / spacing)))
        extra = corner_candidates(p, long_arm, cfg.round_max_angle, cfg.max_candidates)
        near = np.abs((extra[:, None] - cand[None, :] + len(p) // 2) % len(p) - len(p) // 2) <= arm
        extra = extra[~near.any(axis=1)] if len(cand) else extra
        if not len(extra):
            raise sharp_error
        ang_long, _ = interior_angles(p, long_arm)
        allc = np.concatenate([cand, extra])
        order = np.argsort(allc)
        rounded = np.r_[np.zeros(len(cand), bool), np.ones(len(extra), bool)][order]
        ang = ang.copy()
        ang[extra] = ang_long[extra]
        try:
            return _ranked(p, allc[order], ang, rounded, size, spacing, cfg, top)
        except ValueError:
            raise sharp_error from None


def _quad_scores(p: np.ndarray, cand: np.ndarray, ang: np.ndarray, trim: np.ndarray, size: float,
                 cfg: CornerConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every four candidates (in boundary order): their combination, rectangle score, worst angle error."""
    combos = np.array(list(combinations(range(len(cand)), 4)))
    idx = cand[combos]                      # (m, 4), in boundary order
    angles, lengths, area = _quad_terms(p[idx])
    rect_err = ((angles - np.pi / 2) ** 2).sum(axis=1)
    turn_err = ((ang[idx] - np.pi / 2) ** 2).sum(axis=1)
    opp1 = np.minimum(lengths[:, 0], lengths[:, 2]) / np.maximum(lengths[:, 0], lengths[:, 2])
    opp2 = np.minimum(lengths[:, 1], lengths[:, 3]) / np.maximum(lengths[:, 1], lengths[:, 3])
    aspect = (lengths[:, 0] + lengths[:, 2]) / np.maximum(lengths[:, 1] + lengths[:, 3], 1e-12)
    # A frame piece's straight side runs between two true corners: a corner moved onto the foot of a
    # neighbouring tab bends it (tart-324), so straight sides earn a bonus.
    straight = _straight_pairs(p, cand, cfg.straight_deviation, min_chord=0.4 * size, trim=trim)
    n_straight = sum(straight[combos[:, k], combos[:, (k + 1) % 4]] for k in range(4))
    w_straight = cfg.round_weight_straight if trim.any() else cfg.weight_straight
    ends = np.zeros(len(combos))
    if cfg.weight_ends > 0:
        e = np.maximum(_end_deviation(p, cand, trim, cfg.end_fraction) - cfg.end_free, 0.0) ** 2
        ends = np.sum([e[combos[:, k], combos[:, (k + 1) % 4]] for k in range(4)], axis=0)
    score = (area / size ** 2 - cfg.weight_rect * rect_err - cfg.weight_turn * turn_err
             - cfg.weight_sides * (2 - opp1 - opp2) + w_straight * n_straight - cfg.weight_ends * ends)
    score[(aspect > cfg.max_aspect) | (aspect < 1 / cfg.max_aspect)] = -np.inf
    return combos, score, np.degrees(np.abs(angles - np.pi / 2).max(axis=1))


def _ranked(p: np.ndarray, cand: np.ndarray, ang: np.ndarray, rounded: np.ndarray, size: float, spacing: float,
            cfg: CornerConfig, top: int) -> list[Breakpoints]:
    """The best acceptable choices of four of ``cand``, refined; ValueError saying why when there is none."""
    if len(cand) < 4:
        raise ValueError(f"only {len(cand)} sharp convex turns, need 4 corners")
    trim = np.where(rounded, int(round(cfg.round_fit_from * size / spacing)), 0)
    combos, score, worst_all = _quad_scores(p, cand, ang, trim, size, cfg)
    best = int(np.argmax(score))
    if not np.isfinite(score[best]):
        raise ValueError("no four corners with a plausible aspect ratio")
    if worst_all[best] > cfg.max_angle_error:
        raise ValueError(f"corners do not form a rectangle (an angle is {worst_all[best]:.0f} degrees off 90)")
    out: list = []
    snapped: dict = {}   # candidate -> its refined corner and the sample nearest it: choices share corners

    def snap(i: int, r: bool) -> tuple[np.ndarray, int]:
        if (i, r) not in snapped:
            x = refine_corner(p, i, size, spacing, cfg, r)
            snapped[i, r] = x, int(np.argmin(np.linalg.norm(p - x, axis=1)))
        return snapped[i, r]

    for k in np.argsort(-score):
        if len(out) >= top or not np.isfinite(score[k]):
            break
        if worst_all[k] > cfg.max_angle_error:
            continue
        chosen = cand[combos[k]]
        corners = [snap(int(i), bool(r)) for i, r in zip(chosen, rounded[combos[k]])]
        refined = np.array([x for x, _ in corners])
        split = np.array([j for _, j in corners])
        if len(set(split.tolist())) < 4 or not np.all(np.diff(np.sort(split)) > 0):
            split = chosen
        # Keep boundary order after snapping.
        order = np.argsort(split)
        rounding = tuple(float(cfg.round_fit_from * size) if r else 0.0 for r in rounded[combos[k]][order])
        out.append(Breakpoints(split[order], refined[order], float(score[k]), float(worst_all[k]), rounding))
    return out
