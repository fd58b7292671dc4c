"""Side bookkeeping shared by the frame and interior stages.

A piece placed with orientation o has side (o + k) % 4 facing direction k,
where directions are, counter-clockwise on screen, 0 left, 1 bottom, 2 right,
3 top: an upright piece (o = 0) has its sides 0..3 facing left, bottom,
right, top, as the vision stage orders them.
"""

from __future__ import annotations

import numpy as np

from ..match import Candidates
from ..match.score import procrustes_2d
from ..model import Piece
from ..vision.sides import front_view_sides

LEFT, BOTTOM, RIGHT, TOP = 0, 1, 2, 3
OPPOSITE = {LEFT: RIGHT, RIGHT: LEFT, TOP: BOTTOM, BOTTOM: TOP}
STEP = {LEFT: (0, -1), RIGHT: (0, 1), TOP: (-1, 0), BOTTOM: (1, 0)}  # (drow, dcol) towards the neighbour
BIG = 1e6  # "almost infinity" (the paper's word) for pairs that cannot mate


def facing(o: int, direction: int) -> int:
    """The side of a piece with orientation ``o`` that faces ``direction``."""
    return (o + direction) % 4


class PairCost:
    """Score of any two piece sides as a mating: the matching score, or BIG when they cannot mate."""

    def __init__(self, pieces: list[Piece], cand: Candidates):
        self.kinds = {p.id: [s.kind for s in front_view_sides(p)] for p in pieces}
        t = cand.table
        self.index = {(int(p), int(s)): i for i, (p, s) in enumerate(zip(t.piece, t.side))}
        self.tab_pos = np.full(len(t), -1)
        self.tab_pos[cand.tab_ids] = np.arange(len(cand.tab_ids))
        self.blank_pos = np.full(len(t), -1)
        self.blank_pos[cand.blank_ids] = np.arange(len(cand.blank_ids))
        if cand.dense is None:
            self.sparse = {(int(a), int(b)): float(s) for a, b, s in zip(cand.tab, cand.blank, cand.score)}
            self.dense = None
        else:
            self.dense = cand.dense
        self.table = t
        # The median over sides of their best candidate's score: the scale of a typical true mating.
        best = cand.best_score
        self.best_mate = cand.best_mate   # each side's best candidate (-1: none)
        found = best[np.isfinite(best)]
        self.median_best = float(np.median(found)) if len(found) else 0.25
        self.loop_unit: float | None = None  # set by jigsolve.assemble.interior.loop_unit
        # Typical side length, px: the scale of the loop-closure error (see mating_motion).
        self.side_length = float(np.median(t.arclength)) if len(t) else 1.0
        self._motions: dict[tuple[tuple[int, int], tuple[int, int]], tuple[float, float, float] | None] = {}
        self.overrides: dict[tuple[tuple[int, int], tuple[int, int]], float] = {}
        self.confirmed: dict[tuple[int, int], tuple[int, int]] = {}   # side -> its verified mate
        self._cache: dict[tuple[tuple[int, int], tuple[int, int]], float] = {}

    def __call__(self, a: tuple[int, int], b: tuple[int, int]) -> float:
        """Cost of piece side a = (piece, side) mating piece side b."""
        key = (a, b) if a <= b else (b, a)
        if key in self.overrides:
            return self.overrides[key]
        if self.confirmed and self._vetoed(a, b):
            return BIG  # one of the two sides is verified to mate another side
        # The beam asks for the same matings over and over: keep answers as Python floats.
        hit = self._cache.get(key)
        if hit is None:
            hit = self._cache[key] = self._lookup(a, b)
        return hit

    def _lookup(self, a: tuple[int, int], b: tuple[int, int]) -> float:
        i, j = self.index.get(a), self.index.get(b)
        if i is None or j is None:  # a flat side
            return BIG
        # Either way round that the kinds allow (both, for two sides of either kind; one was scored).
        s = min((self._score(t, u) for t, u in self._tab_blank(i, j)), default=np.inf)   # none: tab against tab...
        return float(s) if np.isfinite(s) else BIG

    def _tab_blank(self, i: int, j: int) -> list[tuple[int, int]]:
        """The ways round, (tab, blank) as table rows, that the kinds of sides ``i`` and ``j`` allow."""
        return [(t, u) for t, u in ((i, j), (j, i)) if self.tab_pos[t] >= 0 and self.blank_pos[u] >= 0]

    def _vetoed(self, a: tuple[int, int], b: tuple[int, int]) -> bool:
        """Whether side ``a`` or ``b`` is verified to mate another side (:meth:`confirm`)."""
        return self.confirmed.get(a, b) != b or self.confirmed.get(b, a) != a

    def _score(self, tab: int, blank: int) -> float:
        if self.dense is not None:
            return self.dense[self.tab_pos[tab], self.blank_pos[blank]]
        return self.sparse.get((tab, blank), np.inf)  # not among either side's candidates

    def mating_motion(self, a: tuple[int, int], b: tuple[int, int]) -> tuple[float, float, float] | None:
        """Rigid motion (rotation, rad; translation x, y, px) taking the frame of side a's piece onto side
        b's piece when the two sides mate, or None when they cannot (flat, tab against tab...).

        The least-squares fit of the whole sides (II-B 7), as the score, in each piece's front-view frame.
        """
        key = (a, b)
        if key not in self._motions:
            i, j = self.index.get(a), self.index.get(b)
            if i is None or j is None or not self._tab_blank(i, j):
                self._motions[key] = None
            elif self.tab_pos[i] >= 0 and self.blank_pos[j] >= 0:
                _, theta, t = procrustes_2d(self.table.points[i], self.table.points[j][::-1])
                self._motions[key] = (theta, float(t[0]), float(t[1]))
            else:
                theta, tx, ty = self.mating_motion(b, a)
                c, s = np.cos(theta), np.sin(theta)
                self._motions[key] = (-theta, -(c * tx + s * ty), -(-s * tx + c * ty))
        return self._motions[key]

    @property
    def mutual_fraction(self) -> float:
        """Fraction of the sides with candidates that are their best candidate's best: how well the pair
        scores alone separate the mates (synthetic default pieces about 1, similar shapes far less)."""
        has = self.best_mate >= 0
        if not has.any():
            return 1.0
        i = np.flatnonzero(has)
        return float(np.mean(self.best_mate[self.best_mate[i]] == i))

    def mutual_best(self, a: tuple[int, int]) -> tuple[int, int] | None:
        """The (piece, side) whose best candidate is side ``a`` and which is ``a``'s best, else None."""
        i = self.index.get(a)
        if i is None or self.best_mate[i] < 0 or self.best_mate[self.best_mate[i]] != i:
            return None
        j = self.best_mate[i]
        return int(self.table.piece[j]), int(self.table.side[j])

    def why_not(self, a: tuple[int, int], b: tuple[int, int]) -> str:
        """Why sides ``a`` and ``b`` cannot mate (their cost is BIG): 'flat', 'kinds' (tab against tab, blank
        against blank), 'verified' (ruled out by the verification loop) or 'unscored' (the pre-filters set
        them aside, or neither is among the other's candidates: sides too unlike, or misread)."""
        i, j = self.index.get(a), self.index.get(b)
        if i is None or j is None:
            return "flat"
        if ((a, b) if a <= b else (b, a)) in self.overrides or self._vetoed(a, b):
            return "verified"
        return "unscored" if self._tab_blank(i, j) else "kinds"

    def set(self, a: tuple[int, int], b: tuple[int, int], value: float) -> None:
        """Feedback from verification (Fig. 1): fix the cost of one mating."""
        self.overrides[(a, b) if a <= b else (b, a)] = value

    def confirm(self, a: tuple[int, int], b: tuple[int, int]) -> None:
        """A mating verified correct (Fig. 1): its cost becomes 0, and every other mating of either side
        "almost infinity" (the rest of its row and column of the score matrix)."""
        self.set(a, b, 0.0)
        self.confirmed[a], self.confirmed[b] = b, a

    def reject(self, a: tuple[int, int], b: tuple[int, int]) -> None:
        """A mating verified incorrect (Fig. 1): "almost infinity"."""
        self.set(a, b, BIG)

    def flats(self, pid: int) -> list[int]:
        return [k for k, kind in enumerate(self.kinds[pid]) if kind == "flat"]
