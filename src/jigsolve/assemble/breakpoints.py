"""Breakpoints mended by matching: pieces whose sides match nothing get their next-best corners tried.

Beyond the paper, whose vision stage decides the breakpoints once.  Choosing
four corners by how well they form a rectangle fails on pieces cut as
trapezoids (tart-324): a blank's shoulder beats the true corner, two sides
come out wrong, and since they match no other side, the frame or the interior
holds an impossible mating wherever that piece goes.  Such a piece shows
itself in the matching: a side whose best candidate scores far above a
typical true mating, or that has none.  For those pieces the next choices of
breakpoints (:func:`jigsolve.vision.pipeline.other_breakpoints`, with
looser rectangle tests than vision's) are scored against every other
piece's sides, and a choice is taken when its sides match
like true mates and much better than the piece's own.  Two neighbours with
wrong corners hide each other's true side, so the repair runs again on the
new scores while it mends pieces, with more choices each round.  A choice keeps
the piece's flat sides, except that an interior piece may gain one that runs
straight: a frame piece cut as a trapezoid whose corners vision put on tab necks.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..match import Candidates, MatchConfig
from ..match.candidates import best_scores_against
from ..match.prefilter import side_chords, side_descriptors
from ..model import Piece
from ..vision.corners import CornerConfig
from ..config import check_numbers
from ..parallel import Forked


def _looser_corners() -> CornerConfig:
    # The matching judges each choice, so the rectangle tests may be looser than vision's own (trapezoid cuts),
    # and blunter turns are candidates too: a corner cut on a slant turns 150-160 degrees over the arm (feather-300).
    return replace(CornerConfig(), max_candidates=30, max_angle_error=35.0, max_aspect=2.5, max_turn_angle=165.0)


@dataclass(frozen=True)
class BreakpointRepairConfig:
    """Which pieces get other breakpoints tried (those whose sides match nothing) and how many; tuned on
    tart-324."""

    enabled: bool = True
    suspect_ratio: float = 2.0     # a side whose best candidate scores above this x the median best (or has none)
                                   # makes its piece a suspect (a misread side may still find a mate at 2-3)
    alternatives: int = 40         # next-best choices of breakpoints tried per suspect
    corners: CornerConfig = field(default_factory=_looser_corners)   # how those choices are made
    accept_ratio: float = 0.7      # a choice is taken when its sides' mean best score is below this x the piece's
    accept_below: float = 2.0      # ... and below this x the median best: its sides match like true mates
    max_suspects: int = 40         # more suspects than this and than ``max_suspect_share`` of the pieces: not a
    max_suspect_share: float = 0.25  # few bad corners (pieces missing, another puzzle mixed in), leave them
    new_flat_deviation: float = 0.03  # a choice may give an interior piece one flat side that strays no more
                                      # than this fraction of its chord from it
    corner_flat_deviation: float = 0.06  # ... and an edge piece a second one beside its first, both straying no
                                         # more than this (a corner of dark print on a dark board: its outline
                                         # wobbles, and vision put a corner on one flat side)
    rounds: int = 3                # repairs on the new scores while one mends pieces; round k tries k x
                                   # ``alternatives`` choices (those left are the hard ones, and few)

    def __post_init__(self) -> None:
        check_numbers(self)


def _matchability(points: np.ndarray, kinds: list[str], piece_id: int, cand: Candidates, cfg: MatchConfig,
                  median: float, memo: dict, bound: float = np.inf, cap: float = 20.0) -> float:
    """Mean over a piece's tab and blank sides of its best score against all other sides, over ``median``.

    ``memo`` keeps each side's score by its samples (a piece's choices of breakpoints share most sides).  Once
    the sides scored show the mean at ``bound`` or more, the rest are left: the value returned is then a
    lower bound, still at least ``bound``.
    """
    keep = [k for k, kind in enumerate(kinds) if kind != "flat"]
    if not keep:
        return cap
    keys = [(kinds[k], points[k].tobytes()) for k in keep]
    total = 0.0
    for k, key in sorted(zip(keep, keys), key=lambda kk: kk[1] not in memo):   # the sides known first
        if key not in memo:
            memo[key] = best_scores_against(points[k:k + 1], np.array([kinds[k] == "tab"]), piece_id, cand.table,
                                            cfg)[0]
        total += min(memo[key] / median, cap)
        if total >= bound * len(keep):
            return total / len(keep)
    return float(np.mean([min(memo[key] / median, cap) for key in keys]))   # in the sides' order, as always


def _median_best(cand: Candidates) -> float | None:
    """The median over the sides of their best candidate's score; None when no side has one."""
    finite = cand.best_score[np.isfinite(cand.best_score)]
    return float(np.median(finite)) if len(finite) else None


def _frame_kept(kinds: list[str], new_sides, cfg: BreakpointRepairConfig) -> bool:
    """Whether new breakpoints keep the piece's flat sides, or add one that runs straight as a cut frame side
    does: an interior piece's first (a trapezoid frame piece read as interior, animals-513), or an edge piece's
    second, beside the first (a corner piece read as an edge, one corner put on a flat side: dark print on a
    dark board); a flat side is never lost."""
    new_flat = [s for s in new_sides if s.kind == "flat"]
    if len(new_flat) == kinds.count("flat"):
        return True
    if kinds.count("flat") > 1 or len(new_flat) != kinds.count("flat") + 1:
        return False
    if len(new_flat) == 2 and not any(new_sides[k].kind == new_sides[k - 1].kind == "flat" for k in range(4)):
        return False
    limit = cfg.new_flat_deviation if len(new_flat) == 1 else cfg.corner_flat_deviation
    points = np.stack([np.asarray(s.points, float) for s in new_flat])
    return bool(np.all(side_descriptors(points)[1] / side_chords(points) <= limit))


def suspects(cand: Candidates, cfg: BreakpointRepairConfig = BreakpointRepairConfig()) -> list[int]:
    """The pieces with a side whose best candidate scores above ``cfg.suspect_ratio`` x the median best, or
    that has none: their breakpoints may be wrong."""
    median = _median_best(cand)
    if median is None:
        return []
    bad = ~(cand.best_score <= cfg.suspect_ratio * median)
    return sorted({int(p) for p in cand.table.piece[np.flatnonzero(bad)]})


def suspect_limit(n_pieces: int, cfg: BreakpointRepairConfig = BreakpointRepairConfig()) -> int:
    """How many suspects the repair takes on: ``max_suspects`` or ``max_suspect_share`` of the pieces."""
    return max(cfg.max_suspects, int(cfg.max_suspect_share * n_pieces))


def repair_rounds(pieces: list[Piece], cand: Candidates, rescore, match_cfg: MatchConfig = MatchConfig(),
                  cfg: BreakpointRepairConfig = BreakpointRepairConfig(), workers: int = 1
                  ) -> tuple[list[Piece], Candidates, list]:
    """:func:`repair_breakpoints` again on the new scores (``rescore(pieces)`` gives them) while it mends pieces,
    at most ``cfg.rounds`` times, round k with k x ``cfg.alternatives`` choices.

    Returns the pieces, their scores and the records of every round (a piece
    mended twice keeps its first ``before``).
    """
    records: dict[int, dict] = {}
    for k in range(1, cfg.rounds + 1):
        pieces, mended = repair_breakpoints(pieces, cand, match_cfg, replace(cfg, alternatives=k * cfg.alternatives),
                                             workers)
        if not mended:
            break
        for r in mended:
            records[r["piece"]] = {**r, "before": records.get(r["piece"], r)["before"]}
        cand = rescore(pieces)
    return pieces, cand, list(records.values())


def repair_breakpoints(pieces: list[Piece], cand: Candidates, match_cfg: MatchConfig = MatchConfig(),
                       cfg: BreakpointRepairConfig = BreakpointRepairConfig(), workers: int = 1
                       ) -> tuple[list[Piece], list[dict]]:
    """Pieces with their breakpoints mended where the matching shows them wrong.

    Returns the pieces (repaired ones replaced) and one record per repair:
    the piece, and its sides' mean best score before and after, in units of
    the median best score.  ``workers`` forked processes share the suspects.
    """
    if not cfg.enabled:
        return pieces, []
    suspect_ids = suspects(cand, cfg)
    if not suspect_ids or len(suspect_ids) > suspect_limit(len(pieces), cfg):
        return pieces, []
    median = _median_best(cand)
    assert median is not None   # there are suspects, so some side has a best candidate
    by_id = {p.id: p for p in pieces}
    shares = [suspect_ids[k::workers] for k in range(max(1, min(workers, len(suspect_ids))))]
    jobs = [(_mended_share, ([by_id[p] for p in ids], cand, match_cfg, cfg, median)) for ids in shares]
    if len(jobs) > 1:
        with Forked(jobs) as forked:
            done = forked.results()
    else:
        done = [fn(*args) for fn, args in jobs]
    results = dict(zip((p for ids in shares for p in ids), (r for rs in done for r in rs)))
    out, repaired = dict(by_id), []
    for pid in suspect_ids:
        result = results[pid]
        if result is not None:
            out[pid], record = result
            repaired.append(record)
    return [out[p.id] for p in pieces], repaired


def _mended_share(pieces: list[Piece], cand: Candidates, match_cfg: MatchConfig, cfg: BreakpointRepairConfig,
                  median: float, progress=None) -> list:
    """:func:`_mended` of each of ``pieces`` (a :class:`jigsolve.parallel.Forked` job)."""
    return [_mended(p, cand, match_cfg, cfg, median) for p in pieces]


def _mended(piece: Piece, cand: Candidates, match_cfg: MatchConfig, cfg: BreakpointRepairConfig,
            median: float) -> tuple[Piece, dict] | None:
    """A suspect piece on its best other choice of breakpoints, with the record of the repair; None when no
    choice's sides match like true mates and much better than its own."""
    from ..vision.pipeline import VisionConfig, carried_colours, other_breakpoints
    from ..vision.sides import front_view_sides

    if piece.back:
        return None   # the table holds front views; a back's mirrored sides are not tried here
    sides = front_view_sides(piece)
    if any(s.points is None for s in sides):
        return None
    kinds = [s.kind for s in sides]
    memo: dict = {}
    own = _matchability(np.stack([s.points for s in sides]), kinds, piece.id, cand, match_cfg, median, memo)
    choice = None
    for alt in other_breakpoints(piece, VisionConfig(corners=cfg.corners), top=cfg.alternatives, colours=False):
        if not _frame_kept(kinds, alt.sides, cfg):
            continue
        bound = min(cfg.accept_ratio * own, cfg.accept_below, choice[0] if choice else np.inf)
        m = _matchability(np.stack([s.points for s in alt.sides]), [s.kind for s in alt.sides], piece.id, cand,
                          match_cfg, median, memo, bound)
        if m < bound:
            choice = (m, alt)
    if choice is None:
        return None
    return carried_colours(choice[1], piece), {"piece": piece.id, "before": round(own, 3),
                                               "after": round(choice[0], 3)}
