"""The picture cue: colour continuity across a mating, beside the shape score.

Beyond the paper, which matches shapes alone (its pieces are apictorial).
When the fronts carry a picture, the colours just inside two mating sides
continue each other; on white pieces, backs, or a plain card they do not
tell mates apart, and the cue is left out (:func:`picture_informative`).

The vision stage reads each side's colour profile from the scan
(:mod:`jigsolve.vision.colour`): CIE Lab (L 0-100) just inside the piece at
each sample point.  Two mating sides run opposite ways, so the tab's sample i
meets the blank's sample n - 1 - i; their distance is the RMS colour
difference (Lab units, about "delta E") over the samples, leaving out the
ends, where the strip leaves the side at the corners.

Beside the colours themselves, the seam's gradients: where the sides carry
their colours at several depths (``Side.strip``), each side's gradient
predicts the step across the seam, and the step the other side shows is
weighed by the Mahalanobis distance under that side's own gradient
statistics, both ways (Gallagher, "Jigsaw puzzles with pieces of unknown
orientation", CVPR 2012: the MGC).  The colour term is the sum of the RMS
difference and of each depth pair's MGC (its square root, in Lab units),
each in units of its median over the compatible pairs.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

PICTURE_MODES = ("auto", "on", "off")


@dataclass(frozen=True)
class PictureConfig:
    """The picture cue of :func:`jigsolve.match.all_pairs`."""

    mode: str = "auto"                  # "auto": used when picture_informative says so; "on"; "off"
    weight: float = 1.0                 # weight of the colour term against the shape score, each measured in
                                        # its median over the compatible pairs (nearly all of them wrong)
    trim: float = 0.1                   # fraction of the samples left out at each end of a side
    # auto: the cue is used when the matings the shapes are surest of (mutual best, best under
    # confident_ratio x the second) differ in colour by less than informative_below x the median pair.
    informative_below: float = 0.6
    confident_ratio: float = 0.6
    min_confident: int = 8
    # ... or when the colours are sure of themselves: at least evident_fraction of the sides (and
    # min_confident) have a mutual best by colour under confident_ratio x either side's second best.
    evident_fraction: float = 0.1
    # ... or when adding the colours (at the first weight step) gives at least added_mutual more of the sides a
    # mutual best mate than the shapes alone: the colours then agree with the shapes where either is sure
    added_mutual: float = 0.1
    gradient: bool = True               # add the seam's gradient compatibility (needs Side.strip)
    gradient_eps: float = 10.0          # added to each gradient covariance's diagonal, Lab units squared
    strip_depths_px: tuple[float, ...] = (4.0, 8.0, 16.0)   # the depths of Side.strip (as the vision's), px
    # a gradient term of more than this many MB (8 bytes a scored pair: 0.8 GB on 5000 pieces) is computed
    # again for each pass over it, not held beside the sum: the same scores, in 15 % more time
    hold_term_mb: float = 512.0
    # the weight is raised to weight x one of weight_steps when the combined scores then have more mutual
    # best matings, by at least step_gain of the sides (shapes that tell little, as a template cut's)
    weight_steps: tuple[float, ...] = (1.0, 2.0, 4.0, 8.0)
    step_gain: float = 0.03
    # "auto": the colours also read deeper in (the strip's depths but its shallowest), and those kept when they
    # give more of the sides a mutual best mate (the cut's blur reaching past the shallowest depth: small
    # pieces, soft photos); "on": always the deeper; "off": never
    deep: str = "auto"

    def __post_init__(self) -> None:
        if self.mode not in PICTURE_MODES:
            raise ValueError(f"picture mode must be one of {', '.join(PICTURE_MODES)}, got {self.mode!r}")
        if self.weight < 0:
            raise ValueError(f"picture weight must be >= 0, got {self.weight}")
        if not 0 <= self.trim < 0.5:
            raise ValueError(f"picture trim must be in [0, 0.5), got {self.trim}")
        if not 0 < self.added_mutual <= 1:
            raise ValueError(f"picture added_mutual must be in (0, 1], got {self.added_mutual}")
        if not 0 < self.evident_fraction <= 1:
            raise ValueError(f"picture evident_fraction must be in (0, 1], got {self.evident_fraction}")
        if not self.weight_steps or min(self.weight_steps) <= 0:
            raise ValueError(f"picture weight_steps must be positive numbers, got {self.weight_steps}")
        if self.deep not in PICTURE_MODES:
            raise ValueError(f"picture deep must be one of {', '.join(PICTURE_MODES)}, got {self.deep!r}")
        if not self.gradient_eps > 0:
            raise ValueError(f"picture gradient_eps must be positive, got {self.gradient_eps}")


def colour_distance(tabs: np.ndarray, blanks: np.ndarray, trim: float = 0.1) -> np.ndarray:
    """RMS colour difference (Lab units) of every tab profile (rows) against every blank (columns).

    ``tabs`` (a, n, 3), ``blanks`` (b, n, 3); the blank is read backwards (mating sides run opposite
    ways) and ``trim`` of the samples is left out at each end.  Squared differences expand into a
    matrix product, so this costs one (a x 3m) by (3m x b) multiplication.
    """
    n = tabs.shape[1]
    k = int(round(trim * n))
    x = tabs[:, k: n - k].reshape(len(tabs), -1).astype(np.float64)
    y = blanks[:, ::-1][:, k: n - k].reshape(len(blanks), -1).astype(np.float64)
    m = (n - 2 * k)
    d2 = (x * x).sum(axis=1)[:, None] + (y * y).sum(axis=1)[None, :] - 2.0 * x @ y.T
    return np.sqrt(np.maximum(d2, 0.0) / m)


def pair_colour_distance(tabs: np.ndarray, blanks: np.ndarray, trim: float = 0.1) -> np.ndarray:
    """RMS colour difference (Lab units) of each tab profile against the blank profile beside it
    (``tabs`` and ``blanks`` (p, n, 3), pair by pair); as :func:`colour_distance`, for pairs."""
    n = tabs.shape[1]
    k = int(round(trim * n))
    d = tabs[:, k: n - k] - blanks[:, ::-1][:, k: n - k]
    return np.sqrt(np.mean(np.sum(d.astype(np.float64) ** 2, axis=2), axis=1))


def pair_colour_distance_of(colours: np.ndarray, tab: np.ndarray, blank: np.ndarray, trim: float = 0.1,
                            batch: int = 20000) -> np.ndarray:
    """:func:`pair_colour_distance` of the sides ``tab`` and ``blank`` (indices into ``colours`` (K, n, 3)),
    ``batch`` pairs at a time: on 5000 pieces their profiles gathered at once would take 1.5 GB."""
    return np.concatenate([pair_colour_distance(colours[tab[s: s + batch]], colours[blank[s: s + batch]], trim)
                           for s in range(0, len(tab), batch)] or [np.zeros(0)])


def picture_informative(shape: np.ndarray, colour: np.ndarray, tab: np.ndarray, blank: np.ndarray,
                        n_sides: int, cfg: PictureConfig = PictureConfig()) -> tuple[bool, dict]:
    """Whether the colours tell true matings apart: compare the colour distance of the matings the
    shapes are surest of with that of all pairs.

    ``shape`` and ``colour`` are the scores of the pairs (``tab``, ``blank``: side indices, < n_sides).
    Returns the decision and what it was based on.
    """
    order = np.lexsort((shape, tab))
    best_b = np.full(n_sides, -1)
    first = order[np.r_[True, np.diff(tab[order]) != 0]] if len(order) else order
    best_b[tab[first]] = blank[first]
    order = np.lexsort((shape, blank))
    first = order[np.r_[True, np.diff(blank[order]) != 0]] if len(order) else order
    best_t = np.full(n_sides, -1)
    best_t[blank[first]] = tab[first]
    # the second best score of each tab, for the confidence ratio
    second = np.full(n_sides, np.inf)
    best = np.full(n_sides, np.inf)
    np.minimum.at(best, tab, shape)
    rest = shape.copy()
    rest[shape <= best[tab]] = np.inf
    np.minimum.at(second, tab, rest)
    mutual = (best_b[tab] == blank) & (best_t[blank] == tab)
    confident = mutual & (shape < cfg.confident_ratio * second[tab])
    median_all = float(np.median(colour)) if len(colour) else 0.0
    info = {"confident_matings": int(confident.sum()), "median_colour": round(median_all, 3)}
    if confident.sum() < cfg.min_confident or median_all <= 0:
        return False, info
    ratio = float(np.median(colour[confident])) / median_all
    info["confident_colour_ratio"] = round(ratio, 3)
    return ratio < cfg.informative_below, info


def gradient_compatibility(tabs: np.ndarray, blanks: np.ndarray, depths: tuple[float, float], trim: float = 0.1,
                           eps: float = 10.0) -> np.ndarray:
    """Mahalanobis gradient compatibility (Gallagher 2012) of every tab (rows) with every blank (columns).

    Parameters
    ----------
    tabs, blanks : ndarray (a, n, 2, 3) and (b, n, 2, 3)
        Lab colours at two depths inside each side (``Side.strip``), the shallower first.
    depths : (float, float)
        The two depths, px.  The seam's step, from one side's shallow sample to the other's, spans
        twice the shallow depth; each side's gradient between its depths is scaled to it.
    trim : float
        Fraction of the samples left out at each end of a side.
    eps : float
        Added to the diagonal of each side's gradient covariance, Lab units squared: a side of one
        flat colour has none, and would call any step impossible.

    Returns
    -------
    ndarray (a, b)
        The mean squared Mahalanobis distance of the seam's step from each side's gradients, both
        ways summed (Lab units squared over the covariance: dimensionless); the blank is read backwards.
    """
    return seam_compatibility(seam_gradients(tabs, depths, trim, eps),
                              seam_gradients(blanks, depths, trim, eps, backwards=True))


@dataclass(frozen=True, eq=False)
class SeamGradients:
    """What the MGC needs of each side, once per side: its shallow colours in seam order (a, m, 3) and,
    from its gradient's mean and covariance, the terms of the quadratic form it weighs a step by."""

    near: np.ndarray     # (a, m, 3)
    prec: np.ndarray     # (a, 9): the inverse gradient covariance, flattened
    py: np.ndarray       # (a, m * 3): the inverse covariance times the colour the side predicts beyond the seam
    pyy: np.ndarray      # (a,): that prediction's own quadratic term
    xx: np.ndarray       # (a, 9): the sum over samples of near near', flattened

    def rows(self, sl: slice) -> "SeamGradients":
        return SeamGradients(self.near[sl], self.prec[sl], self.py[sl], self.pyy[sl], self.xx[sl])


def seam_gradients(strips: np.ndarray, depths: tuple[float, float], trim: float = 0.1, eps: float = 10.0,
                   backwards: bool = False) -> SeamGradients:
    """Each side's part of :func:`gradient_compatibility` (``strips`` (a, n, 2, 3); ``backwards`` for blanks,
    read in the tab's direction)."""
    n = strips.shape[1]
    k = int(round(trim * n))
    s = (strips[:, ::-1] if backwards else strips)[:, k: n - k].astype(np.float64)
    near = s[:, :, 0]
    g = (near - s[:, :, 1]) * (2.0 * depths[0] / (depths[1] - depths[0]))
    mu = g.mean(axis=1)
    dev = g - mu[:, None]
    prec = np.linalg.inv(np.einsum("ami,amj->aij", dev, dev) / g.shape[1] + eps * np.eye(3))
    y = near + mu[:, None]                  # the other side's colour each side predicts, (a, m, 3)
    py = np.einsum("aij,amj->ami", prec, y)
    return SeamGradients(near, prec.reshape(len(prec), 9), py.reshape(len(py), -1), np.einsum("ami,ami->a", py, y),
                         np.einsum("bmi,bmj->bij", near, near).reshape(len(near), 9))


def seam_compatibility(tabs: SeamGradients, blanks: SeamGradients) -> np.ndarray:
    """The MGC (a, b) of :func:`gradient_compatibility` from the sides' :class:`SeamGradients`."""
    return _predicted_step(tabs, blanks) + _predicted_step(blanks, tabs).T


def _predicted_step(sides: SeamGradients, others: SeamGradients) -> np.ndarray:
    """One way of the MGC: how far each of ``others``' shallow colours lies from each side's shallow colour
    plus its mean gradient, under that side's gradient covariance (a, b)."""
    x = others.near
    # sum_i (x_i - y_i)' P (x_i - y_i), expanded so that every (a, b) pair costs two matrix products
    quad = sides.prec @ others.xx.T - 2.0 * sides.py @ x.reshape(len(x), -1).T
    return (quad + sides.pyy[:, None]) / x.shape[1]


@dataclass(frozen=True, eq=False)
class BestTwo:
    """Each row's and each column's two smallest entries of a score given in row blocks, and where the
    smallest lies: what the mutual-best tests read, without the whole score in memory at once."""

    row_best: np.ndarray     # (rows,) each row's best column (the first of equals)
    row_two: np.ndarray      # (rows, 2) each row's smallest and second smallest
    col_best: np.ndarray     # (cols,) each column's best row (the first of equals)
    col_two: np.ndarray      # (2, cols) each column's smallest and second smallest
    shape: tuple[int, int]


def best_two(chunks: Iterable[np.ndarray]) -> BestTwo:
    """The :class:`BestTwo` of a score given as row blocks (tabs by all blanks), one block at a time.

    Parameters
    ----------
    chunks : iterable of ndarray (m_i, n)
        Consecutive row blocks of one (sum m_i, n) score; inf where a pair cannot mate.

    Returns
    -------
    BestTwo
        As ``argmin`` and ``partition`` over the stacked score give them (ties: the first row or column).
    """
    rows, twos, col_best, col_two, n_rows, n_cols = [], [], None, None, 0, 0
    for d in chunks:
        n_cols = d.shape[1]
        if not d.size:
            n_rows += len(d)
            continue
        rows.append(np.argmin(d, axis=1))
        # a copy: the slice of a partitioned block would keep the whole block alive
        twos.append(np.partition(d, 1, axis=1)[:, :2].copy() if n_cols > 1 else np.c_[d, np.full(len(d), np.inf)])
        best, two = np.argmin(d, axis=0) + n_rows, (np.partition(d, 1, axis=0)[:2] if len(d) > 1
                                                   else np.r_[d, np.full((1, n_cols), np.inf)])
        if col_best is None:
            col_best, col_two = best, two
        else:   # a block's best beats the rows before only when strictly smaller: the first of equals stays
            new = two[0] < col_two[0]
            second = np.where(new, np.minimum(col_two[0], two[1]), np.minimum(two[0], col_two[1]))
            col_best, col_two = np.where(new, best, col_best), np.vstack([np.minimum(col_two[0], two[0]), second])
        n_rows += len(d)
    empty = np.zeros(0, int)
    return BestTwo(np.concatenate(rows) if rows else empty, np.vstack(twos) if twos else np.zeros((0, 2)),
                   col_best if col_best is not None else empty,
                   col_two if col_two is not None else np.zeros((2, 0)), (n_rows, n_cols))


def _mutual(b: BestTwo) -> np.ndarray:
    """Whether each row's best column has that row as its best."""
    return b.col_best[b.row_best] == np.arange(len(b.row_best))


def evident_matings(chunks: Iterable[np.ndarray], ratio: float) -> int:
    """How many tabs have a mutual best blank in the picture score alone, under ``ratio`` times the
    second best of both: the colours' own confidence, shape aside.

    ``chunks``: the score's row blocks (tabs by all blanks), inf where a pair cannot mate; read one at a time.
    """
    b = best_two(chunks)
    if min(b.shape) < 2:
        return 0
    row, r2, c2 = b.row_best, b.row_two, b.col_two
    mutual = _mutual(b) & np.isfinite(r2[:, 1]) & np.isfinite(c2[1, row])   # a second to beat
    sure = (r2[:, 0] < ratio * r2[:, 1]) & (c2[0, row] < ratio * c2[1, row])
    return int((mutual & sure).sum())


def mutual_fraction(chunks: Iterable[np.ndarray]) -> float:
    """The fraction of tabs (rows) whose best blank has them as its best, over the smaller side count;
    ``chunks`` are row blocks of one score, inf where a pair cannot mate, read one at a time."""
    b = best_two(chunks)
    if not min(b.shape):
        return 0.0
    return float((_mutual(b) & np.isfinite(b.row_two[:, 0])).sum() / min(b.shape))


def _order_key(v: np.ndarray) -> np.ndarray:
    """Each float's bits as an unsigned integer that sorts as the floats do (uint64)."""
    u = np.ascontiguousarray(v, np.float64).view(np.uint64)
    return np.where(u >> np.uint64(63), ~u, u | np.uint64(1 << 63))


def median_of(blocks: Callable[[], Iterable[np.ndarray]], bits: int = 20) -> float:
    """The median of the values of many blocks, exactly as ``np.median`` of their concatenation gives it,
    without the concatenation: on 5000 pieces each score block set is 0.8 GB, and the median's copy again.

    Parameters
    ----------
    blocks : callable
        Returns an iterable of 1-D arrays of finite floats (the blocks' values), afresh at each call: the values
        are read twice, for a histogram of their leading bits and for the values in the bins that hold the
        middle.
    bits : int
        The histogram's bins are the first ``bits`` bits of each value's order key.

    Returns
    -------
    float
        nan without values.
    """
    shift = np.uint64(64 - bits)
    counts = np.zeros(2 ** bits, np.int64)
    for v in blocks():
        counts += np.bincount((_order_key(v) >> shift).astype(np.int64), minlength=2 ** bits)
    n = int(counts.sum())
    if n == 0:
        return float("nan")
    below = np.concatenate([[0], np.cumsum(counts)])
    ranks = ((n - 1) // 2, n // 2)
    held = np.unique([int(np.searchsorted(below, r, side="right")) - 1 for r in ranks])
    middle = np.sort(np.concatenate([np.asarray(v, np.float64)[np.isin(_order_key(v) >> shift, held.astype(np.uint64))]
                                     for v in blocks()]))
    a, b = (float(middle[r - below[held[0]]]) for r in ranks)
    return (a + b) / 2


def table_colours(pieces, table) -> tuple[np.ndarray | None, str]:
    """Colour profiles (K, n, 3) of a :class:`~jigsolve.match.SideTable`'s sides, from the pieces' sides.

    Returns (profiles, "") or (None, why not): backs show no picture, and
    every side must carry its colours (from :mod:`jigsolve.vision`).
    """
    from ..vision.sides import front_view_sides

    if any(p.back for p in pieces):
        return None, "back scans show no picture"
    by_id = {p.id: p for p in pieces}
    out = np.zeros((len(table), table.points.shape[1], 3), np.float32)
    for i, (pid, k) in enumerate(zip(table.piece, table.side)):
        c = front_view_sides(by_id[int(pid)])[int(k)].colours
        if c is None or len(c) != out.shape[1]:
            return None, f"piece {int(pid)} side {int(k)} carries no colours (pieces not from scans)"
        out[i] = c
    return out, ""


def table_strips(pieces, table) -> np.ndarray | None:
    """Colour strips (K, n, d, 3) of a side table's sides, or None when any side has none."""
    from ..vision.sides import front_view_sides

    by_id = {p.id: p for p in pieces}
    strips = [front_view_sides(by_id[int(pid)])[int(k)].strip for pid, k in zip(table.piece, table.side)]
    if not strips or any(s is None for s in strips) or len({s.shape for s in strips}) != 1:
        return None
    return np.stack(strips).astype(np.float32)
