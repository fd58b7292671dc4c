"""Scores of all compatible side pairs, kept as a candidate structure (II-B 7).

Every tab is scored against every compatible blank at once: for a shift the
sums C = sum p.q and S = sum p x q of all pairs are matrix products, so the
closed-form Procrustes residual of millions of pairs costs a few BLAS calls.
Work is split into chunks of tabs, run on threads (``workers``) or on a
dask.distributed cluster (``dask_address``); the result is the same.

The structure keeps, for every side, its ``top_k`` best candidates with the
score, shift and rigid motion of each, and optionally the dense score matrix
for small puzzles.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..config import check_numbers
from ..parallel import dask_client
from ..model import Piece
from .picture import (PictureConfig, colour_distance, evident_matings, median_of, mutual_fraction,
                      pair_colour_distance_of, picture_informative, seam_compatibility, seam_gradients, table_colours,
                      table_strips)
from .prefilter import (PrefilterConfig, compatible, counter_depth, either_kind, length_compatible, side_chords,
                        side_descriptors)


@dataclass(frozen=True)
class MatchConfig:
    """Local matching (II-B 7): ``slack`` and ``top_k`` are the user's, ``chunk`` and ``dense_limit`` tuning."""

    slack: int = 0             # samples left out at each end of a side; see side_score
    top_k: int = 40            # candidates kept per side (the beam takes up to 40 on ambiguous sides)
    chunk: int = 512           # tabs per work unit
    dense_limit: int = 6000    # keep the dense matrix when tabs x blanks is at most this squared
    prefilter: PrefilterConfig = field(default_factory=PrefilterConfig)
    picture: PictureConfig = field(default_factory=PictureConfig)

    def __post_init__(self) -> None:
        check_numbers(self, at_least_one=("top_k", "chunk", "dense_limit"), whole=("slack",))


@dataclass(frozen=True, eq=False)
class SideTable:
    """All non-flat sides of a set of pieces, in the front view, as arrays."""

    piece: np.ndarray      # (K,) piece id
    side: np.ndarray       # (K,) side index 0..3 within the piece (front view)
    is_tab: np.ndarray     # (K,) bool; the others are blanks
    points: np.ndarray     # (K, n, 2) samples at equal arclength, px
    arclength: np.ndarray  # (K,) px
    depth: np.ndarray      # (K,) farthest distance of the side from its chord, px
    either: np.ndarray     # (K,) bool: matched as a tab and as a blank, whatever is_tab says (see prefilter)
    chord: np.ndarray      # (K,) distance between the side's corners, px

    @classmethod
    def from_pieces(cls, pieces: list[Piece], prefilter: PrefilterConfig = PrefilterConfig()) -> "SideTable":
        from ..vision.sides import front_view_sides
        from .score import check_side

        rows = []
        for p in pieces:
            for k, s in enumerate(front_view_sides(p)):
                if s.kind == "flat":
                    continue
                if s.points is None:
                    raise ValueError(f"piece {p.id} side {k}: no sample points (run the vision stage first)")
                rows.append((p.id, k, s.kind == "tab", check_side(s.points, f"piece {p.id} side {k}")))
        if not rows:
            raise ValueError("no tab or blank sides to match")
        n = {len(r[3]) for r in rows}
        if len(n) > 1:
            raise ValueError(f"sides must all have the same number of samples, got {sorted(n)}")
        pts = np.stack([r[3] for r in rows])
        arclength, depth = side_descriptors(pts)
        return cls(np.array([r[0] for r in rows]), np.array([r[1] for r in rows]),
                   np.array([r[2] for r in rows]), pts, arclength, depth,
                   either_kind(depth, counter_depth(pts), prefilter), side_chords(pts))

    @property
    def can_be_tab(self) -> np.ndarray:
        return self.is_tab | self.either

    @property
    def can_be_blank(self) -> np.ndarray:
        return ~self.is_tab | self.either

    def __len__(self) -> int:
        return len(self.piece)


@dataclass(frozen=True, eq=False)
class Candidates:
    """Scored side pairs: each row (tab a, blank b) with the motion taking a's piece frame onto b's.

    A side of either kind (``table.either``) is among the tabs and among the blanks; a pair of two such
    sides is kept once, with the lower index as the tab.
    """

    table: SideTable
    tab: np.ndarray          # (P,) index into table
    blank: np.ndarray        # (P,) index into table
    score: np.ndarray        # (P,) RMS residual / mean side length
    shift: np.ndarray        # (P,) int
    rotation: np.ndarray     # (P,) radians
    translation: np.ndarray  # (P, 2) px
    pairs_scored: int        # pairs that passed the pre-filters and were scored
    pairs_total: int         # tab x blank pairs before the pre-filters
    dense: np.ndarray | None = None  # (tabs, blanks) scores, inf where filtered; rows/cols = tab_ids/blank_ids
    tab_ids: np.ndarray | None = None
    blank_ids: np.ndarray | None = None
    picture: dict = field(default_factory=dict)   # whether the picture cue was used, and why (see match.picture)

    def for_side(self, i: int) -> list[tuple[int, float]]:
        """The candidate matings of one side, best first.

        Parameters
        ----------
        i : int
            Index of the side in :attr:`table` (``4 * piece index + side``).

        Returns
        -------
        list of (int, float)
            (other side's index, score) pairs; the score is the least-squares
            distance of II-B 7, in pixels (lower is better).
        """
        start, other, score = self._by_side
        a, b = start[i], start[i + 1]
        return [(int(j), float(sc)) for j, sc in zip(other[a:b], score[a:b])]

    @cached_property
    def best_score(self) -> np.ndarray:
        """(K,) each side's best candidate's score; inf where it has none."""
        start, _, score = self._by_side
        out = np.full(len(self.table), np.inf)
        has = start[1:] > start[:-1]
        out[has] = score[start[:-1][has]]
        return out

    @cached_property
    def best_mate(self) -> np.ndarray:
        """(K,) each side's best candidate (the other side's index); -1 where it has none."""
        start, other, _ = self._by_side
        out = np.full(len(self.table), -1)
        has = start[1:] > start[:-1]
        out[has] = other[start[:-1][has]]
        return out

    @cached_property
    def _by_side(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every pair under both its sides, grouped by side, best first: (start offsets, other side, score)."""
        mine = np.r_[self.tab, self.blank]
        other = np.r_[self.blank, self.tab]
        score = np.r_[self.score, self.score]
        # by side, then score; equal scores in the pairs' order (as a stable argsort of each side's pairs)
        order = np.lexsort((np.r_[np.arange(len(self.tab)), np.arange(len(self.tab))], score, mine))
        start = np.searchsorted(mine[order], np.arange(len(self.table) + 1))
        return start, other[order], score[order]


def _score_block(tabs: np.ndarray, blanks: np.ndarray, tab_len: np.ndarray, blank_len: np.ndarray,
                 mask: np.ndarray, slack: int) -> tuple[np.ndarray, np.ndarray]:
    """Scores and best shifts of every tab (rows) against every blank (columns).

    ``tabs`` (a, n, 2), ``blanks`` (b, n, 2); ``mask`` (a, b) marks the pairs to score.  The rotation of
    each best fit is left to :func:`_rotations`, for the pairs kept: on 5000 pieces the rotations of all
    pairs would take 0.8 GB.
    """
    n = tabs.shape[1]
    core = tabs[:, slack: n - slack]
    m = core.shape[1]
    pc = core - core.mean(axis=1, keepdims=True)
    px, py = pc[..., 0], pc[..., 1]
    pp = (pc * pc).sum(axis=(1, 2))
    rev = blanks[:, ::-1]
    best = np.full(mask.shape, np.inf)
    best_shift = np.zeros(mask.shape, np.int16)
    better = np.empty(mask.shape, bool)
    for d in range(2 * slack + 1):   # the temporaries in place: two threads hold several blocks each
        w = rev[:, d: d + m]
        qc = w - w.mean(axis=1, keepdims=True)
        qx, qy = qc[..., 0], qc[..., 1]
        qq = (qc * qc).sum(axis=(1, 2))
        C = px @ qx.T
        C += py @ qy.T
        S = px @ qy.T
        S -= py @ qx.T
        fit = np.hypot(C, S, out=C)
        del S
        fit *= 2.0
        rss = np.add(pp[:, None], qq[None, :])
        rss -= fit
        del fit, C
        np.less(rss, best, out=better)
        np.copyto(best, rss, where=better)
        best_shift[better] = d
        del rss
    length = 0.5 * (tab_len[:, None] + blank_len[None, :])
    score = np.sqrt(np.maximum(best, 0.0) / m) / np.maximum(length, 1e-12)
    score[~mask] = np.inf
    return score, best_shift


def _rotations(table: SideTable, a: np.ndarray, b: np.ndarray, shift: np.ndarray, slack: int,
               batch: int = 4096) -> np.ndarray:
    """The rotation (radians) of the least-squares fit of each pair (tab a, blank b) at its best ``shift``:
    the angle :func:`_score_block` fits, pair by pair, its sums in the same order."""
    n = table.points.shape[1]
    m = n - 2 * slack
    rev = np.ascontiguousarray(table.points[:, ::-1].transpose(0, 2, 1))   # (sides, 2, n), blanks read back
    windows = np.lib.stride_tricks.sliding_window_view(rev, m, axis=2)    # (sides, 2, shifts, m), a view
    core = np.ascontiguousarray(table.points[:, slack: n - slack].transpose(0, 2, 1))
    core -= core.mean(axis=2, keepdims=True)
    out = np.empty(len(a))
    for s in range(0, len(a), batch):
        sl = slice(s, s + batch)
        p = core[a[sl]]
        q = windows[b[sl], :, shift[sl]]                                   # (pairs, 2, m)
        q -= q.mean(axis=2, keepdims=True)
        px, py, qx, qy = p[:, 0], p[:, 1], q[:, 0], q[:, 1]
        out[sl] = np.arctan2((px * qy).sum(axis=1) - (py * qx).sum(axis=1),
                             (px * qx).sum(axis=1) + (py * qy).sum(axis=1))
    return out


def _chunk_job(args) -> tuple[int, np.ndarray, np.ndarray]:
    start, tabs, blanks, tab_len, blank_len, mask, slack = args
    s, d = _score_block(tabs, blanks, tab_len, blank_len, mask, slack)
    return start, s, d


def _motion(table: SideTable, a: np.ndarray, b: np.ndarray, shift: np.ndarray, rot: np.ndarray,
            slack: int) -> np.ndarray:
    """Translations of the best motions of pairs (a, b), given their shifts and rotations."""
    n = table.points.shape[1]
    m = n - 2 * slack
    pc = table.points[:, slack: n - slack].mean(axis=1)[a]   # each tab's core centroid, once per side
    # The mean of each blank's window from cumulative sums: one gather per pair, not m.
    cs = np.concatenate([np.zeros((len(table), 1, 2)), np.cumsum(table.points[:, ::-1], axis=1)], axis=1)
    qc = (cs[b, shift + m] - cs[b, shift]) / m
    c, s = np.cos(rot), np.sin(rot)
    return qc - np.stack([c * pc[:, 0] - s * pc[:, 1], s * pc[:, 0] + c * pc[:, 1]], axis=1)


def all_pairs(pieces: list[Piece], cfg: MatchConfig = MatchConfig(), workers: int = 1,
              dask_address: str | None = None, progress=None) -> Candidates:
    """Score every compatible (tab, blank) pair of the pieces' sides and keep the candidates.

    Parameters
    ----------
    pieces : list of Piece
        With side sample points (from :mod:`jigsolve.vision`), all sides the
        same number of samples.
    cfg : MatchConfig
    workers : int
        Threads scoring chunks of tabs (NumPy releases the GIL in its kernels).
    dask_address : str, optional
        Address of a dask.distributed scheduler ("tcp://host:8786"), or a
        ``distributed.Client``; the chunks then run on its workers.
    progress : callable, optional
        ``progress(done, total)`` after each chunk.

    Returns
    -------
    Candidates
        The best ``cfg.keep`` matings of each side with their scores.

    Notes
    -----
    When the sides carry their colours (pieces from scans) and ``cfg.picture``
    allows it, the score adds the colour difference across each pair
    (:mod:`jigsolve.match.picture`) to the shape score, and the candidates
    are the best of that sum; ``Candidates.picture`` says whether it was used
    and why.
    """
    table = SideTable.from_pieces(pieces, cfg.prefilter)
    if cfg.slack < 0 or table.points.shape[1] - 2 * cfg.slack < 4:
        raise ValueError(f"slack {cfg.slack} leaves fewer than 4 of {table.points.shape[1]} samples")
    tab_ids = np.flatnonzero(table.can_be_tab)
    blank_ids = np.flatnonzero(table.can_be_blank)
    if len(tab_ids) == 0 or len(blank_ids) == 0:
        raise ValueError("need both tabs and blanks to match")
    tabs, blanks = table.points[tab_ids], table.points[blank_ids]
    tl, bl = table.arclength[tab_ids], table.arclength[blank_ids]
    skip = table.piece[tab_ids][:, None] == table.piece[blank_ids][None, :]   # a piece never mates itself
    # Two sides of either kind meet both ways round with the same score (the fit is rigid): score one.
    skip |= (table.either[tab_ids][:, None] & table.either[blank_ids][None, :]
             & (tab_ids[:, None] > blank_ids[None, :]))
    pf = cfg.prefilter
    jobs = []
    for start in range(0, len(tab_ids), cfg.chunk):
        sl = slice(start, start + cfg.chunk)
        mask = compatible(table, tab_ids[sl], blank_ids, pf.wide if pf.poor_best_ratio > 0 else pf) & ~skip[sl]
        jobs.append((start, tabs[sl], blanks, tl[sl], bl, mask, cfg.slack))
    results = _run_jobs(jobs, workers, dask_address, progress)
    pairs_scored = _widened_for_poor_sides(table, tab_ids, blank_ids, results, pf)
    k = min(cfg.top_k, len(blank_ids))
    cand = _select(table, tab_ids, blank_ids, results, k, cfg, pairs_scored)
    return _picture_cue(pieces, table, cand, results, cfg, k, pairs_scored)


def _widened_for_poor_sides(table: SideTable, tab_ids: np.ndarray, blank_ids: np.ndarray, results: list,
                            pf: PrefilterConfig) -> int:
    """Leave in the chunks' scores (in place; inf elsewhere) the pairs within the pre-filters, and those within
    the wide ones (:attr:`PrefilterConfig.wide`, as scored) of which both sides are poor (:func:`_poor_sides`)
    and that fit within ``pf.wide_fit`` times the median side's best.  Returns how many pairs are left.

    A misread corner moves a chord or a depth past the pre-filters, and the two true mates are then never
    scored: each finds only poor mates within them.  A side that mates well within them needs no more, and a
    poor side is not offered to it (a wrong mate that beats "cannot be" would hide the misread); nor is a
    pair that fits worse than ``pf.wide_fit`` times the median (on alike shapes such pairs, 17 and more times
    it, only lead the beam astray).
    """
    def narrow(start: int, sc: np.ndarray) -> np.ndarray:
        return compatible(table, tab_ids[start: start + len(sc)], blank_ids, pf)

    poor = _poor_sides(narrow, results, len(blank_ids), pf.poor_best_ratio) if pf.poor_best_ratio > 0 else None
    for start, sc, _ in results:
        keep = narrow(start, sc)
        if poor is not None:
            tabs, blanks, median = poor
            keep |= tabs[start: start + len(sc), None] & blanks[None, :] & (sc <= pf.wide_fit * median)
        sc[~keep] = np.inf
    return int(sum(np.isfinite(sc).sum() for _, sc, _ in results))


def _poor_sides(narrow, results: list, blanks: int, ratio: float) -> tuple[np.ndarray, np.ndarray, float]:
    """(tab rows, blank columns) bool: the sides whose best mate within the pre-filters (``narrow(start, sc)``
    marks a chunk's pairs within them) scores over ``ratio`` times the median side's best, or that have none;
    and that median."""
    tab_best, blank_best = [], np.full(blanks, np.inf)
    for start, sc, _ in results:
        within = np.where(narrow(start, sc), sc, np.inf)
        tab_best.append(within.min(axis=1))
        np.minimum(blank_best, within.min(axis=0), out=blank_best)
    best = np.concatenate(tab_best + [blank_best])
    found = best[np.isfinite(best)]
    median = float(np.median(found)) if len(found) else np.inf
    return ~(best[:-blanks] <= ratio * median), ~(blank_best <= ratio * median), median


def _select(table: SideTable, tab_ids: np.ndarray, blank_ids: np.ndarray, results: list, k: int, cfg: MatchConfig,
            pairs_scored: int, picture: dict | None = None) -> Candidates:
    """The candidates: each side's k best pairs of the chunks' score matrices, with their motions."""
    dense = None
    if len(tab_ids) <= cfg.dense_limit and len(blank_ids) <= cfg.dense_limit:
        dense = np.full((len(tab_ids), len(blank_ids)), np.inf)
    found = []  # (tab row, blank column) of each chunk's row and column k best, and their shifts and scores
    for start, sc, d in results:
        if dense is not None:
            dense[start: start + len(sc)] = sc
        kr, kc = min(k, sc.shape[1]), min(k, len(sc))
        rows = np.repeat(np.arange(len(sc)), kr)
        cols = np.argpartition(sc, kr - 1, axis=1)[:, :kr].ravel()
        crow = np.argpartition(sc, kc - 1, axis=0)[:kc].ravel()
        ccol = np.tile(np.arange(sc.shape[1]), kc)
        i, j = np.r_[rows, crow], np.r_[cols, ccol]
        ok = np.isfinite(sc[i, j])
        i, j = i[ok], j[ok]
        found.append(((start + i) * len(blank_ids) + j, d[i, j], sc[i, j]))
    key, shift, score = (np.concatenate([f[c] for f in found]) if found else np.zeros(0, t)
                         for c, t in enumerate((np.int64, np.int16, float)))
    # The same pair may come from its row and its column: keep one (the first, as np.unique gives it).
    _, first = np.unique(key, return_index=True)
    key, shift, score = key[first], shift[first].astype(int), score[first]
    # A blank's k best overall are among the chunks' k best; trim to k per side.
    pairs = np.stack([key // len(blank_ids), key % len(blank_ids)], axis=1)
    keep = _top_k_per_side(pairs, score, k)
    pairs, shift, score = pairs[keep], shift[keep], score[keep]
    a, b = tab_ids[pairs[:, 0]], blank_ids[pairs[:, 1]]
    rot = _rotations(table, a, b, shift, cfg.slack)
    trans = _motion(table, a, b, shift, rot, cfg.slack) if len(a) else np.zeros((0, 2))
    order = np.lexsort((b, a))
    return Candidates(table, a[order], b[order], score[order], shift[order], rot[order], trans[order],
                      pairs_scored, len(tab_ids) * len(blank_ids), dense, tab_ids, blank_ids,
                      picture if picture is not None else {"used": False})


def _picture_cue(pieces, table: SideTable, shape_cand: Candidates, results: list, cfg: MatchConfig, k: int,
                 pairs_scored: int) -> Candidates:
    """The candidates chosen on shape and colour together; ``shape_cand`` (saying why) when the picture cue
    is off, impossible, or (auto) does not tell the mates apart."""
    pc = cfg.picture

    def without(**why) -> Candidates:
        shape_cand.picture.clear()
        shape_cand.picture.update(used=False, **why)
        return shape_cand

    if pc.mode == "off" or pc.weight == 0:
        return without(reason="off")
    colours, why = table_colours(pieces, table)
    if colours is None:
        if pc.mode == "on":
            raise ValueError(f"the picture cue is on but {why}")
        return without(reason=why)
    pair_colour = pair_colour_distance_of(colours, shape_cand.tab, shape_cand.blank, pc.trim)
    informative, info = picture_informative(shape_cand.score, pair_colour, shape_cand.tab, shape_cand.blank,
                                            len(table), pc)
    strips = table_strips(pieces, table) if pc.gradient else None
    colour, info["gradient"] = _picture_scores(shape_cand, colours, strips, pc.strip_depths_px, results, pc)
    if colour is None:
        return without(reason="no spread in the colours to weigh the cue by", **info)
    evident = evident_matings((np.where(np.isfinite(sc), c, np.inf) for c, (_, sc, _) in zip(colour, results)),
                              pc.confident_ratio)
    sides = min(len(shape_cand.tab_ids), len(shape_cand.blank_ids))
    info["evident_matings"] = evident
    informative |= evident >= max(pc.min_confident, pc.evident_fraction * sides)
    tab_ids, blank_ids = shape_cand.tab_ids, shape_cand.blank_ids
    s_unit = median_of(lambda: (sc[np.isfinite(sc)] for _, sc, _ in results))
    c_unit = _scored_median(colour, results)
    spread = s_unit > 0 and c_unit > 0
    if spread:
        informative |= _adds_mutual(results, colour, pc.weight * pc.weight_steps[0] * s_unit / c_unit, pc, info)
    if not (informative or pc.mode == "on"):
        return without(reason="the colours do not tell the surest matings from the rest, "
                       + ("mate sides by themselves nor add mutual best matings" if spread
                          else "nor mate sides by themselves"), **info)
    if not spread:
        return without(reason="no spread in the scores to weigh the cue by", **info)
    if pc.deep != "off":
        colour, c_unit = _deeper_if_surer(shape_cand, (colour, c_unit, s_unit), strips, results, pc, info)
    # Each cue in units of its median over the compatible pairs (nearly all wrong), back in shape units.
    step, info["mutual_by_weight"] = _weight_step(results, colour, pc.weight * s_unit / c_unit, pc)
    w = pc.weight * step * s_unit / c_unit
    for c, (_, sc, _) in zip(colour, results):   # in place: sc + w c, without another score's worth
        c *= w
        c += sc
    combined = [(start, c, d) for c, (start, _, d) in zip(colour, results)]
    return _select(table, tab_ids, blank_ids, combined, k, cfg, pairs_scored,
                   {"used": True, **info, "shape_unit": round(s_unit, 6), "colour_unit": round(c_unit, 3),
                    "weight": pc.weight * step})


def _scored_median(term: list[np.ndarray], results: list) -> float:
    """The median of a colour term over the pairs the shapes scored (finite scores), chunk by chunk."""
    return median_of(lambda: (c[np.isfinite(sc)] for c, (_, sc, _) in zip(term, results)))


def _deeper_if_surer(cand: Candidates, near: tuple, strips: np.ndarray | None, results: list, pc: PictureConfig,
                     info: dict) -> tuple[list[np.ndarray], float]:
    """The colour term and its median, read deeper into the pieces when that gives more of the sides a mutual
    best mate at the first weight step, else ``near``'s (the term as sampled, its median, the shapes' median).

    Deeper: the colours the mean of the strip's depths but its shallowest, the gradients over those depths
    alone.  Where the cut's blur reaches past the shallowest depth (small pieces, soft photos) the deeper
    colours are the picture's own; where it does not, the shallower tell more, and the mutual best matings
    say which.  ``pc.deep`` "on" takes the deeper always (when the strips allow it).
    """
    colour, c_unit, s_unit = near
    if strips is None or strips.shape[2] < 3:
        return colour, c_unit
    depths = pc.strip_depths_px[1:]
    deep, _ = _picture_scores(cand, strips[:, :, 1:].mean(axis=2), strips[:, :, 1:], depths, results, pc)
    if deep is None:
        return colour, c_unit
    d_unit = _scored_median(deep, results)
    if not d_unit > 0:
        return colour, c_unit
    w = pc.weight * pc.weight_steps[0] * s_unit
    frac = {name: mutual_fraction(sc + w / unit * c for c, (_, sc, _) in zip(term, results))
            for name, term, unit in (("near", colour, c_unit), ("deep", deep, d_unit))}
    info["mutual_by_depth"] = {k: round(v, 4) for k, v in frac.items()}
    take = pc.deep == "on" or frac["deep"] > frac["near"]
    info["colour_depths_px"] = list(depths) if take else "as sampled"
    return (deep, d_unit) if take else (colour, c_unit)


def _adds_mutual(results: list, colour: list[np.ndarray], w: float, pc: PictureConfig, info: dict) -> bool:
    """Whether the colours at weight ``w`` give ``pc.added_mutual`` more of the sides a mutual best mate than
    the shapes alone (both fractions kept in ``info``)."""
    alone = mutual_fraction(sc for _, sc, _ in results)
    added = mutual_fraction(sc + w * c for c, (_, sc, _) in zip(colour, results))
    info["mutual_shapes_alone"], info["mutual_with_colour"] = round(alone, 4), round(added, 4)
    return added >= alone + pc.added_mutual


def _weight_step(results: list, colour: list[np.ndarray], w: float, pc: PictureConfig) -> tuple[float, dict]:
    """The step of ``pc.weight_steps`` the picture's weight ``w`` is multiplied by: the first, unless another
    gives the combined scores ``pc.step_gain`` more mutual best matings; also each step's fraction."""
    frac = {s: mutual_fraction(sc + s * w * c for c, (_, sc, _) in zip(colour, results))
            for s in pc.weight_steps}
    first = pc.weight_steps[0]
    best = max(frac, key=lambda s: (frac[s], -s))
    step = best if frac[best] >= frac[first] + pc.step_gain else first
    return step, {f"{s:g}": round(f, 4) for s, f in frac.items()}


def _picture_scores(cand: Candidates, colours: np.ndarray, strips: np.ndarray | None, depths: tuple[float, ...],
                    results: list, pc: PictureConfig) -> tuple[list[np.ndarray] | None, bool]:
    """The colour term of every scored chunk: the RMS colour difference and (where ``strips``, the sides'
    colours at ``depths`` px in, hold two depths or more) each depth pair's gradient compatibility, each over
    its median on the compatible pairs, summed; None when a term has no spread.  Also whether the gradients
    were used."""
    tab_ids, blank_ids = cand.tab_ids, cand.blank_ids
    out: list[np.ndarray] = []
    finite = [np.isfinite(sc) for _, sc, _ in results]
    # a term larger than this is computed again for each of its three passes rather than held beside the sum
    hold = sum(sc.size for _, sc, _ in results) * 8 <= pc.hold_term_mb * 2 ** 20

    def add(chunk) -> bool:
        """Add the term whose block ``i`` is ``chunk(i)``, in units of its median: False without spread."""
        held = [chunk(i) for i in range(len(results))] if hold or not out else None
        block = (lambda i: held[i]) if held is not None else chunk
        unit = median_of(lambda: (block(i)[f] for i, f in enumerate(finite)))
        if not unit > 0:
            return False
        if not out:   # the first term becomes the sum, in place: c / unit, as 0 + c / unit
            for c in held or ():
                c /= unit
            out.extend(held or ())
            return True
        for i, acc in enumerate(out):
            acc += block(i) / unit
        return True

    rows = [slice(s, s + len(sc)) for s, sc, _ in results]
    if not add(lambda i: colour_distance(colours[tab_ids[rows[i]]], colours[blank_ids], pc.trim)):
        return None, False
    if strips is None or not strips.shape[2] == len(depths) >= 2:
        return out, False
    for j in range(len(depths) - 1):
        pair, two = strips[:, :, j: j + 2], (depths[j], depths[j + 1])
        tabs = seam_gradients(pair[tab_ids], two, pc.trim, pc.gradient_eps)
        blanks = seam_gradients(pair[blank_ids], two, pc.trim, pc.gradient_eps, backwards=True)
        if not add(lambda i, t=tabs, b=blanks: np.sqrt(np.maximum(seam_compatibility(t.rows(rows[i]), b), 0.0))):
            return None, False
    return out, True


def best_scores_against(points: np.ndarray, is_tab: np.ndarray, piece_id: int, table: SideTable,
                        cfg: MatchConfig = MatchConfig()) -> np.ndarray:
    """Each given side's best shape score against the ``table``'s sides of the other kind on other pieces.

    ``points`` (s, n, 2) with ``is_tab`` (s,): sides of one piece (``piece_id``), not necessarily in the
    table (another choice of its breakpoints).  inf where no side passes the pre-filters.
    """
    pts = np.asarray(points, float)
    length, depth = side_descriptors(pts)
    chord = side_chords(pts)
    out = np.full(len(pts), np.inf)
    other = table.piece != piece_id
    for k in range(len(pts)):
        ids = np.flatnonzero(other & (table.can_be_blank if is_tab[k] else table.can_be_tab))
        if not len(ids):
            continue
        ok = length_compatible(chord[k], table.chord[ids], length[k], table.arclength[ids], depth[k],
                               table.depth[ids], cfg.prefilter)
        if not ok.any():
            continue
        ids = ids[ok]
        one, lk = pts[k: k + 1], length[k: k + 1]
        if is_tab[k]:
            sc, _ = _score_block(one, table.points[ids], lk, table.arclength[ids], np.ones((1, len(ids)), bool),
                                    cfg.slack)
        else:
            sc, _ = _score_block(table.points[ids], one, table.arclength[ids], lk, np.ones((len(ids), 1), bool),
                                    cfg.slack)
        out[k] = float(sc.min())
    return out


def _top_k_per_side(pairs: np.ndarray, score: np.ndarray, k: int) -> np.ndarray:
    """Indices of pairs that are among the k best of their tab or of their blank."""
    keep = np.zeros(len(pairs), bool)
    for col in (0, 1):
        order = np.lexsort((score, pairs[:, col]))
        side = pairs[order, col]
        first = np.r_[0, np.flatnonzero(np.diff(side)) + 1]
        rank = np.arange(len(order)) - np.repeat(first, np.diff(np.r_[first, len(order)]))
        keep[order[rank < k]] = True
    return np.flatnonzero(keep)


def _run_jobs(jobs, workers: int, dask_address, progress):
    if dask_address is not None:
        with dask_client(dask_address, "matching on a dask cluster") as client:
            futures = client.map(_chunk_job, jobs, pure=False)
            out = []
            for done, fut in enumerate(futures, 1):
                out.append(fut.result())
                if progress:
                    progress(done, len(jobs))
            return out
    if workers > 1:
        with ThreadPoolExecutor(max_workers=workers) as pool:
            out = []
            for done, res in enumerate(pool.map(_chunk_job, jobs), 1):
                out.append(res)
                if progress:
                    progress(done, len(jobs))
            return out
    out = []
    for done, job in enumerate(jobs, 1):
        out.append(_chunk_job(job))
        if progress:
            progress(done, len(jobs))
    return out


def candidates_to_dict(cand: Candidates) -> dict:
    """The candidate structure as JSON-ready data (format ``jigsolve-candidates/1``).

    Each pair maps the tab's piece frame onto the blank's: x_blank = R x_tab + t,
    with R the rotation by ``rotation_deg`` (clockwise on screen) and t the
    ``translation`` in px; frames are relative to each piece's centroid, in
    the front view.

    Parameters
    ----------
    cand : Candidates

    Returns
    -------
    dict
        ``jigsolve-candidates/1``: the sides, and each side's kept candidates with score, shift and motion.
    """
    t = cand.table
    return {
        "format": "jigsolve-candidates/1",
        "sides": [{"piece": int(p), "side": int(s), "kind": "tab" if tab else "blank", "either_kind": bool(e)}
                  for p, s, tab, e in zip(t.piece, t.side, t.is_tab, t.either)],
        "pairs": [{"tab": int(a), "blank": int(b), "score": round(float(sc), 7), "shift": int(d),
                   "rotation_deg": round(float(np.degrees(r)) % 360.0, 5),
                   "translation": [round(float(x), 4) for x in tr]}
                  for a, b, sc, d, r, tr in zip(cand.tab, cand.blank, cand.score, cand.shift, cand.rotation,
                                                cand.translation)],
        "stats": {"pairs_total": cand.pairs_total, "pairs_scored": cand.pairs_scored, "pairs_kept": len(cand.tab),
                  "either_kind_sides": int(t.either.sum())},
    }
