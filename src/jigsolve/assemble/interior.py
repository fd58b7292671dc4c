"""The interior by beam search (Burdea & Wolfson, II-C, Arrangement of the Puzzle Interior).

Cells are filled from the frame inward in row-major order, so every cell has
its left and upper neighbours placed (and the frame's on the last column and
row).  A candidate (piece, orientation) is scored on all its placed
neighbours; the KBEST cheapest partial solutions survive each stage.
Candidates for a cell come from the matching stage's best mates of the left
neighbour's right side (and of the upper neighbour's lower side), which keeps
each stage to a few thousand evaluations.
"""

from __future__ import annotations

import heapq
import itertools
import math
from dataclasses import dataclass
from typing import Callable, Iterator, cast

import numpy as np

from ..config import check_numbers
from ..match import Candidates
from .sides import BIG, BOTTOM, LEFT, OPPOSITE, RIGHT, STEP, TOP, PairCost, facing


@dataclass(frozen=True)
class BeamConfig:
    """The beam search of the interior (II-C).

    ``kbest`` is the user's (the paper's KBEST: partial solutions kept per cell); the rest are constants
    tuned by measurement on the synthetic and real sets.
    """

    kbest: int = 200      # partial solutions kept per stage (the paper's KBEST)
    per_side: int = 40    # at most this many candidate mates taken from each placed neighbour's side,
    per_side_min: int = 10  # at least this many,
    per_side_ratio: float = 4.0  # and between the two all scoring within this factor of the side's best
    spare_skips: int = 2  # cells that may stay empty beyond the missing pieces
    empty_penalty: float = 4.0  # cost of an adjacency with an empty cell, in median best scores
    loop_weight: float = 1.5    # weight of the loop-closure error of each closed 2 x 2 block; 0: off
    loop_cap: float = 3.0       # a block's error counts at most this many empty adjacencies
    any_side: bool = False      # candidates from every placed neighbour's mates, not only the left and upper
    #                             one's (for filling orders that are not row by row)

    def __post_init__(self) -> None:
        check_numbers(self, at_least_one=("kbest", "per_side", "per_side_min"))


class _State:
    __slots__ = ("cost", "used", "parent", "cell", "pid", "o", "skips", "step", "recent")

    def __init__(self, cost, used, parent, cell, pid, o, skips=0, step=-1, window=0):
        self.cost, self.used, self.parent, self.cell, self.pid, self.o = cost, used, parent, cell, pid, o
        self.skips = skips  # cells left empty so far (pid None)
        self.step = step    # the cell's place in the filling order (-1: the root)
        # The last ``window`` placements, this one last (None: left empty), so that a neighbour a row back
        # is found at once, not by walking the parents; only the beam's states keep it (see beam_fill).
        here = ((pid, o) if pid is not None else None,) if cell is not None else ()
        self.recent = ((parent.recent or ()) + here)[-window:] if window and parent is not None else here


def placed_neighbours(grid_get, cell: tuple[int, int]) -> list[tuple[int, tuple[int, int]]]:
    """(direction, the side of the neighbour there that faces ``cell``) for each placed neighbour of ``cell``."""
    r, c = cell
    out = []
    for direction, (dr, dc) in STEP.items():
        other = grid_get((r + dr, c + dc))
        if other is not None:
            out.append((direction, (other[0], facing(other[1], OPPOSITE[direction]))))
    return out


def cost_against(cost: PairCost, neighbours: list, pid: int, o: int) -> float:
    """Sum of the mating costs of piece ``pid`` with orientation ``o`` against ``neighbours``
    (:func:`placed_neighbours`); the beam looks the neighbours up once per partial solution, not per candidate."""
    total = 0.0
    for direction, side in neighbours:
        total += cost((pid, facing(o, direction)), side)
    return total


def neighbour_cost(grid_get, cost: PairCost, cell: tuple[int, int], pid: int, o: int) -> float:
    """Sum of the mating costs of piece ``pid`` with orientation ``o`` at ``cell`` against its placed neighbours."""
    return cost_against(cost, placed_neighbours(grid_get, cell), pid, o)


_DIAGONALS = ((-1, -1), (-1, 1), (1, -1), (1, 1))


def _compose(first, then):
    """The rigid motion ``then`` after ``first``, each (rotation, tx, ty)."""
    t1, x1, y1 = first
    t2, x2, y2 = then
    c, s = math.cos(t2), math.sin(t2)   # math, not NumPy: scalars in the beam's inner loop
    return t1 + t2, c * x1 - s * y1 + x2, s * x1 + c * y1 + y2


def loop_closure(grid_get, cost: PairCost, cell: tuple[int, int], pid: int, o: int,
                 diagonals=_DIAGONALS, cap: float = np.inf, cache: dict | None = None) -> tuple[float, int]:
    """Loop-closure error of piece ``pid`` with orientation ``o`` at ``cell``, summed over its 2 x 2 blocks
    towards ``diagonals`` ((drow, dcol) of the block's diagonal cell) whose three other cells hold
    pieces; also the number of those blocks with an empty cell.

    Around a block X, A (beside X), D (diagonal), B (above or below X), the matings give X's pose in D's
    frame twice, through A and through B; for the right pieces the two agree up to the fitting error,
    for a wrong X that happens to fit A and B side by side they seldom do.  The paper scores each mating
    alone; this uses what the grid adds.  The error is the RMS distance, over the corners of a square of
    the typical side length L centred on X, between the two poses, divided by L (so it is in the units
    of the side scores): sqrt(|dt|^2 + 2 L^2 sin^2(dtheta / 2)) / L, each block's at most ``cap``.
    ``cache``, a dict, keeps block errors between calls (the beam's partial solutions share most cells).
    """
    total, empty = 0.0, 0
    r, c = cell
    L = cost.side_length
    for dr, dc in diagonals:
        a, b, d = grid_get((r, c + dc)), grid_get((r + dr, c)), grid_get((r + dr, c + dc))
        if a is None or b is None or d is None:
            empty += 1
            continue
        key = (pid, o, dr, dc, a, b, d)
        if cache is not None and key in cache:
            total += min(cache[key], cap)
            continue
        h = RIGHT if dc > 0 else LEFT    # from X to A, and from B to D
        v = BOTTOM if dr > 0 else TOP    # from X to B, and from A to D
        xa = cost.mating_motion((pid, facing(o, h)), (a[0], facing(a[1], OPPOSITE[h])))
        ad = cost.mating_motion((a[0], facing(a[1], v)), (d[0], facing(d[1], OPPOSITE[v])))
        xb = cost.mating_motion((pid, facing(o, v)), (b[0], facing(b[1], OPPOSITE[v])))
        bd = cost.mating_motion((b[0], facing(b[1], h)), (d[0], facing(d[1], OPPOSITE[h])))
        if xa is None or ad is None or xb is None or bd is None:
            err = 0.0  # a side that cannot mate: already BIG in the pair costs
        else:
            t1, x1, y1 = _compose(xa, ad)
            t2, x2, y2 = _compose(xb, bd)
            sin_half = math.sin(0.5 * (t1 - t2))
            err = math.sqrt((x1 - x2) ** 2 + (y1 - y2) ** 2 + 2.0 * L * L * sin_half * sin_half) / L
        if cache is not None:
            cache[key] = err
        total += min(err, cap)
    return total, empty


def loop_unit(cost: PairCost, min_blocks: int = 8) -> float:
    """Factor taking a loop-closure error into the units of the pair scores: the median best score over
    the median loop error of blocks that are almost surely right, those closed by four mutual-best
    matings (X's right and lower sides, and the right and lower neighbours' shared corner).

    Real sides fit each other less exactly than they fit in pose: on the solved toystory-48 the loop
    errors of the true blocks are 2.2 times the median best score (median; starwars-48 4.1, horses 1.6,
    synthetic 1.1), so without this a real puzzle's loops would outweigh its pair scores and the
    empty-cell cost.  Falls back to 1 with fewer than ``min_blocks`` such blocks.  Cached on ``cost``.
    """
    if cost.loop_unit is not None:
        return cost.loop_unit
    errs = []
    for pid in cost.kinds:
        for o in range(4):
            a = cost.mutual_best((pid, facing(o, RIGHT)))
            b = cost.mutual_best((pid, facing(o, BOTTOM)))
            if a is None or b is None or a[0] == b[0]:
                continue
            oa, ob = (a[1] - LEFT) % 4, (b[1] - TOP) % 4
            d = cost.mutual_best((a[0], facing(oa, BOTTOM)))
            if d is None or d[0] in (pid, a[0], b[0]):
                continue
            od = (d[1] - TOP) % 4
            if cost.mutual_best((b[0], facing(ob, RIGHT))) != (d[0], facing(od, LEFT)):
                continue
            grid = {(0, 0): (pid, o), (0, 1): (a[0], oa), (1, 0): (b[0], ob), (1, 1): (d[0], od)}
            errs.append(loop_closure(grid.get, cost, (0, 0), pid, o, ((1, 1),))[0])
    # each block is found from each of its four turns: no matter for a median
    unit = cost.median_best / float(np.median(errs)) if len(errs) >= min_blocks and np.median(errs) > 0 else 1.0
    cost.loop_unit = unit
    return unit


def mates_of(cand: Candidates, index: dict, piece_side: tuple[int, int], k: int, k_min: int | None = None,
             ratio: float | None = None) -> list[tuple[int, int]]:
    """The best (piece, side) mates of one piece side, from the candidate structure: the ``k`` best, or,
    with ``k_min`` and ``ratio``, those scoring within ``ratio`` times the best, at least ``k_min`` and
    at most ``k`` of them.

    The adaptive count follows how ambiguous a side is: on distinctive shapes the true mate is the best
    by far and one or two candidates do; on similar shapes (``--similar``) it is often not among the
    first ten (measured: first for 25 % of sides, in the ten best for 70 %), and the loop closure of the
    beam needs it among the candidates to pick it.
    """
    i = index.get(piece_side)
    if i is None:
        return []
    t = cand.table
    found = cand.for_side(i)[:k]
    if k_min is not None and ratio is not None and found:
        limit = ratio * found[0][1]
        found = found[:max(k_min, sum(1 for _, sc in found if sc <= limit))]
    return [(int(t.piece[j]), int(t.side[j])) for j, _ in found]


def constrained_order(fixed: set, cells: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """``cells`` in the order that fills, each time, the cell with the most neighbours already decided (fixed
    or filled before it; ties row by row): a beam filling around placed pieces meets them early.

    Parameters
    ----------
    fixed : set of (row, col)
    cells : list of (row, col)

    Returns
    -------
    list of (row, col)
    """
    decided, left, order = set(fixed), set(cells), []
    while left:
        cell = min(left, key=lambda x: (-sum((x[0] + dr, x[1] + dc) in decided for dr, dc in STEP.values()), x))
        order.append(cell)
        decided.add(cell)
        left.remove(cell)
    return order


def fill_interior(frame_cells: dict[tuple[int, int], tuple[int, int]], interior: list[int], rows: int, cols: int,
                  cost: PairCost, cand: Candidates, cfg: BeamConfig = BeamConfig(), progress=None
                  ) -> tuple[dict[tuple[int, int], tuple[int, int]], float]:
    """Place the interior pieces in the cells inside the frame.

    Parameters
    ----------
    frame_cells : dict
        (row, col) -> (piece, orientation) of the frame.
    interior : list of int
        Ids of the interior pieces.

    Returns
    -------
    (cells, cost)
        All placements (frame included) of the best full solution and its
        total interior cost.
    """
    order = [(r, c) for r in range(1, rows - 1) for c in range(1, cols - 1)]
    any_turn = {p: (0, 1, 2, 3) for p in interior}
    return beam_fill(frame_cells, order, lambda cell: any_turn, cost, cand, cfg, progress)


@dataclass(eq=False)
class _Search:
    """What every step of :func:`beam_fill` reads: the cells, the pieces, the costs and their caches."""

    fixed: dict
    order: list
    allowed: Callable
    cost: PairCost
    cfg: BeamConfig
    bit: dict                  # piece -> its bit in a partial solution's mask of used pieces
    mates: Callable            # (piece, side) -> its candidate mates among the pool
    free_cells: int            # cells a partial solution may leave empty
    empty_cost: float          # an adjacency with an empty cell
    unit: float                # the loop closure's unit
    rank: dict                 # cell -> its place in the order
    in_grid: set
    feedback: bool             # the verification loop has ruled matings in or out
    loop_cache: dict
    window: int                # placements each partial solution keeps at hand (:func:`lookback`)


def _search(fixed, order, allowed, cost: PairCost, cand: Candidates, cfg: BeamConfig) -> _Search:
    t = cand.table
    index = {(int(p), int(s)): i for i, (p, s) in enumerate(zip(t.piece, t.side))}
    pool = sorted({p for cell in order for p in allowed(cell)})
    bit = {p: 1 << k for k, p in enumerate(pool)}  # used pieces as a bit mask: cheap to copy
    mates_cache: dict = {}

    def mates(ps):
        if ps not in mates_cache:
            mates_cache[ps] = [m for m in mates_of(cand, index, ps, cfg.per_side, cfg.per_side_min,
                                                   cfg.per_side_ratio) if m[0] in bit]
        return mates_cache[ps]

    # With fewer pieces than cells (pieces missing, or one taken for a frame piece), a cell may
    # stay empty at a penalty: a few times a typical best mating per placed neighbour.
    # Also a couple of skips when the counts agree: a piece whose breakpoints vision got wrong has
    # sides that fit nowhere, and forcing a piece into its cell would derail the rest; its cell is
    # better left for the elimination at the end.
    free_cells = max(0, len(order) - len(pool)) + cfg.spare_skips
    # Every grid adjacency is counted once, when the later of its two cells is decided: the
    # mating's score when both hold a piece, else ``empty_cost``.  So partial solutions with and
    # without empty cells compare fairly, and a piece put where it has no neighbour gains nothing.
    rank = {cell: k for k, cell in enumerate(order)}
    return _Search(fixed, order, allowed, cost, cfg, bit, mates, free_cells, cfg.empty_penalty * cost.median_best,
                   loop_unit(cost) if cfg.loop_weight else 1.0, rank, set(order) | set(fixed),
                   bool(cost.overrides or cost.confirmed), {}, lookback(rank))


def lookback(rank: dict[tuple[int, int], int], most: int = 512) -> int:
    """How many steps back in the filling order (``rank``: cell -> its place) a cell's furthest earlier
    neighbour (diagonals included) was filled, plus one, at most ``most``: the window of placements a
    partial solution keeps (row by row, a row)."""
    back = 0
    for (r, c), k in rank.items():
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                j = rank.get((r + dr, c + dc), k)
                back = max(back, k - j)
    return min(back + 1, most)


def _around(sx: _Search, step: int, cell) -> tuple[list, tuple]:
    """The neighbours of ``cell`` decided before it, and the 2 x 2 blocks it closes (three other cells decided)."""
    r, c = cell

    def decided_before(x):
        return x in sx.in_grid and (x in sx.fixed or sx.rank.get(x, step) < step)

    decided = [(r + dr, c + dc) for dr, dc in STEP.values() if decided_before((r + dr, c + dc))]
    blocks = tuple((dr, dc) for dr, dc in _DIAGONALS
                   if all(decided_before(x) for x in ((r, c + dc), (r + dr, c), (r + dr, c + dc)))
                   ) if sx.cfg.loop_weight else ()
    return decided, blocks


def _candidates(sx: _Search, around, ok) -> list[tuple[int, int]]:
    """(piece, orientation) among the left neighbour's mates, then the upper one's, allowed here (used or not)."""
    seen = set()
    cands = []
    for direction, facing_side in around:
        if direction not in (LEFT, TOP) and not sx.cfg.any_side:
            continue
        for pid, side in sx.mates(facing_side):
            o = (side - direction) % 4  # that side must face the neighbour
            if pid in ok and o in ok[pid] and (pid, o) not in seen:
                seen.add((pid, o))
                cands.append((pid, o))
    return cands


def _scored(sx: _Search, around, ok, cache: dict) -> list[tuple[float, int, int, int, int]]:
    """(mating cost, place, piece, orientation, piece bit) of each candidate :func:`_candidates` gives (used
    or not), cheapest first, ties in the candidates' order (``place``).

    The candidates and their costs depend on the placed neighbours alone, and the beam's partial solutions
    at one cell share most of them: ``cache`` (one per cell) keeps them by neighbours.
    """
    key = tuple(around)
    hit = cache.get(key)
    if hit is None:
        hit = sorted((cost_against(sx.cost, around, pid, o), k, pid, o, sx.bit[pid])
                     for k, (pid, o) in enumerate(_candidates(sx, around, ok)))
        cache[key] = hit
    return hit


def _ways(sx: _Search, st: _State, cell, ok, decided, blocks, cache: dict) -> tuple[Iterator, tuple | None]:
    """Every way ``st`` can go on at ``cell``, with a lower bound of its cost: an iterator of the placements
    as (bound, place, piece, orientation, closes), by bound then place, made as they are asked for; and the
    empty cell as one such tuple, or None (``cache``: :func:`_scored`'s, one per cell)."""
    placed = _lookup(st, sx.fixed, sx.rank)
    n_empty = sum(placed(nb) is None for nb in decided)
    around = placed_neighbours(placed, cell)
    base = st.cost + sx.empty_cost * n_empty
    used = st.used
    fresh: Iterator[tuple] = (h for h in _scored(sx, around, ok, cache) if not used & h[4])
    first = next(fresh, None)
    if first is None or (sx.feedback and first[0] >= BIG):
        # No candidate among the neighbours' best mates, or (with verification feedback) all of them
        # ruled out: try every free piece.  Not without feedback: there it costs ten times the time
        # (measured on the 104s) for states that are wrong anyway.
        free = [(p, o) for p, turns in ok.items() if not used & sx.bit[p] for o in turns]
        fresh = iter(sorted((cost_against(sx.cost, around, p, o), k, p, o, 0) for k, (p, o) in enumerate(free)))
        first = next(fresh, None)
    # The loop closure comes later, for the few that may still make the beam (it only adds).
    closes = placed if blocks else None

    def placements(h=first):
        while h is not None:
            yield base + h[0], h[1], h[2], h[3], closes if h[0] < BIG else None
            h = next(fresh, None)
    empty = None
    if st.skips < sx.free_cells:
        empty = (st.cost + sx.empty_cost * (max(1, len(decided)) + sx.cfg.loop_weight * len(blocks)),
                 math.inf, None, None, None)
    return placements(), empty


def _in_order(ways: list[tuple[Iterator, tuple | None]]) -> Iterator[tuple]:
    """The ways of every partial solution (:func:`_ways`, one pair per partial solution) as (bound, index of
    the partial solution, piece, orientation, closes), in the order of a stable sort by bound of all of them
    listed solution by solution, each's placements in its candidates' order and the empty cell last.

    Made lazily: a heap holds each partial solution's ways of its cheapest bound not yet given, so only the
    ways the beam reaches are ever made (on tart-324 a few hundred of each cell's ten thousand or more).
    """
    heap: list = []
    peek = [next(it, None) for it, _ in ways]
    count = [0] * len(ways)

    def load(s):   # every way of partial solution s at its next bound: equal bounds are ordered by place
        x, it = peek[s], ways[s][0]
        lead = x[0]
        while x is not None and x[0] == lead:
            heapq.heappush(heap, (x[0], s, x[1], x))
            count[s] += 1
            x = next(it, None)
        peek[s] = x

    for s, (_, empty) in enumerate(ways):
        if peek[s] is not None:
            load(s)
        if empty is not None:
            heapq.heappush(heap, (empty[0], s, math.inf, empty))
    while heap:
        bound, s, place, x = heapq.heappop(heap)
        if place != math.inf:
            count[s] -= 1
            if not count[s] and peek[s] is not None:
                load(s)
        yield bound, s, x[2], x[3], x[4]


def _keep_kbest(sx: _Search, ways: Iterator[tuple], beam: list[_State], cell, blocks, step: int) -> list[_State]:
    """The KBEST cheapest of the ``ways`` (:func:`_in_order`), the loop closure added to those that may
    still make it."""
    cfg = sx.cfg
    kept: list = []  # max-heap by cost (negated) of the KBEST best so far
    for k, (lower, s, pid, o, placed) in enumerate(ways):
        if len(kept) >= cfg.kbest and lower >= -kept[0][0]:
            break  # in order of a lower bound: nothing later can enter
        total = lower
        if placed is not None:
            # A block's error is capped: one poor fit on a real piece (a breakpoint off) must not make
            # leaving its cell empty the cheaper choice, yet a wrong piece must stay dear.
            err, n_open = loop_closure(placed, sx.cost, cell, pid, o, blocks,
                                       cfg.loop_cap * sx.empty_cost / sx.unit, sx.loop_cache)
            total += cfg.loop_weight * (err * sx.unit + sx.empty_cost * n_open)
        item = (-total, -k, beam[s], pid, o)  # -k: of equal costs the one first in the bound's order stays
        if len(kept) < cfg.kbest:
            heapq.heappush(kept, item)
        elif total < -kept[0][0]:
            heapq.heapreplace(kept, item)
    kept.sort(key=lambda e: (-e[0], -e[1]))
    return [_State(-neg, st.used | sx.bit[pid] if pid is not None else st.used, st, cell, pid, o,
                   st.skips + (pid is None), step, sx.window) for neg, _, st, pid, o in kept]


def beam_fill(fixed: dict[tuple[int, int], tuple[int, int]], order: list[tuple[int, int]], allowed,
              cost: PairCost, cand: Candidates, cfg: BeamConfig = BeamConfig(), progress=None
              ) -> tuple[dict[tuple[int, int], tuple[int, int]], float]:
    """Fill ``order``'s cells, in that order, by a beam search keeping the KBEST partial solutions (II-C).

    Parameters
    ----------
    fixed : dict
        (row, col) -> (piece, orientation) placed beforehand (the frame).
    order : list of (row, col)
        Cells to fill; each should have a placed neighbour to its left or above
        when it comes (row-major order from a placed frame or corner).
    allowed : callable
        ``allowed(cell)`` -> dict piece -> orientations the piece may take in
        that cell (frame cells take frame pieces with their flat sides out).
    cost, cand
        The pair costs and the matching stage's candidates.
    cfg : BeamConfig
    progress : callable, optional
        ``progress(done, total)`` after each cell.

    Returns
    -------
    (cells, cost)
        All placements (``fixed`` included) of the best full solution and the
        cost of what it added.
    """
    sx = _search(fixed, order, allowed, cost, cand, cfg)
    beam = [_State(0.0, 0, None, None, None, None)]
    for step, cell in enumerate(order):
        ok = allowed(cell)
        decided, blocks = _around(sx, step, cell)
        cache: dict = {}
        ways = _in_order([_ways(sx, st, cell, ok, decided, blocks, cache) for st in beam])
        first = next(ways, None)
        if first is None:
            break
        old, beam = beam, _keep_kbest(sx, itertools.chain([first], ways), beam, cell, blocks, step)
        for st in old:
            st.recent = None   # the new beam has copied what it needs: the old one's windows go
        if progress:
            progress(step + 1, len(order))
    best = beam[0]
    cells = dict(fixed)
    st = best
    while st is not None and st.cell is not None:
        if st.pid is not None:
            cells[st.cell] = (st.pid, st.o)
        st = st.parent
    return cells, best.cost


def _lookup(state: _State, frame_cells: dict, rank: dict):
    """A function (row, col) -> (piece, orientation) or None for the partial solution ``state``;
    ``rank`` gives each cell's place in the filling order."""
    chain: dict = {}
    st = state
    recent = state.recent or ()

    def get(cell):
        if cell in frame_cells:
            return frame_cells[cell]
        k = rank.get(cell)
        if k is None:
            return None
        back = state.step - k
        if back < 0:
            return None   # not filled yet
        if back < len(recent):
            return recent[-1 - back]
        if cell in chain:
            return chain[cell]
        nonlocal st
        # Beyond the window: walk back the parents.  The chain holds cells in decreasing filling order:
        # stop once past the one asked for.
        while st is not None and st.step >= k:
            chain[st.cell] = (st.pid, st.o) if st.pid is not None else None
            st = st.parent
        return chain.get(cell)
    return get


def adjacent_matings(cells: dict):
    """Every adjacent placed pair once (right and lower neighbours), in ``cells``' order:
    ((piece, side), (piece, side), direction from the first to the second)."""
    for (r, c), (pid, o) in cells.items():
        for direction in (RIGHT, BOTTOM):
            dr, dc = STEP[direction]
            nb = cells.get((r + dr, c + dc))
            if nb is not None:
                yield (pid, facing(o, direction)), (nb[0], facing(nb[1], OPPOSITE[direction])), direction


def adjacent_costs(cells: dict, cost: PairCost):
    """The mating cost of every adjacent placed pair (each once: right and lower neighbours)."""
    for a, b, _ in adjacent_matings(cells):
        yield cost(a, b)


def total_cost(cells: dict, cost: PairCost) -> float:
    """Sum of the mating costs over all adjacent placed pairs."""
    return float(sum(adjacent_costs(cells, cost)))


def grid_cost(cells: dict, cost: PairCost, cfg: BeamConfig = BeamConfig()) -> float:
    """What the beam minimises, for a finished grid: every adjacent pair's mating cost plus
    ``cfg.loop_weight`` times every 2 x 2 block's loop-closure error (blocks with an empty cell left
    out), so that solutions found in different ways compare."""
    total = total_cost(cells, cost)
    loop_weight = cfg.loop_weight
    if loop_weight:
        unit = loop_unit(cost)
        cap = cfg.loop_cap * cfg.empty_penalty * cost.median_best / unit
        for (r, c), (pid, o) in cells.items():
            # each block once, from its top-left cell
            err, _ = loop_closure(cells.get, cost, (r, c), pid, o, ((1, 1),), cap)
            total += loop_weight * err * unit
    return total


def count_big(cells: dict, cost: PairCost) -> int:
    """Adjacent pairs that cannot mate (a sign of a wrong placement)."""
    return sum(1 for c in adjacent_costs(cells, cost) if c >= BIG)


def _swap_suspects(cells: dict, cost: PairCost, worst_fraction: float, max_suspects: int) -> list:
    """The cells next to matings clearly worse than usual (among the costliest ``worst_fraction``, over three
    times the median), sorted, at most ``max_suspects``: a right solution has none."""
    edges = []
    for (r, c), (pid, o) in cells.items():
        for direction in (RIGHT, BOTTOM):
            dr, dc = STEP[direction]
            nb = cells.get((r + dr, c + dc))
            if nb is not None:
                edges.append((cost((pid, facing(o, direction)), (nb[0], facing(nb[1], OPPOSITE[direction]))),
                              (r, c), (r + dr, c + dc)))
    if not edges:
        return []
    edges.sort(key=lambda e: -e[0])
    k = max(1, int(len(edges) * worst_fraction))
    median = edges[len(edges) // 2][0]
    suspects: list = []
    for e in (e for e in edges[:k] if e[0] > 3.0 * median):
        for cell in e[1:]:
            if cell not in suspects:
                suspects.append(cell)
    return sorted(suspects[:max_suspects])


def _swap_gain(cells: dict, cost: PairCost, a: tuple[int, int], b: tuple[int, int]):
    """What swapping the pieces of cells ``a`` and ``b`` (each turned its best way) saves of the total mating
    cost: (gain, new a, new b)."""
    pa, oa = cells[a]
    pb, ob = cells[b]
    moved = {a: (pb, ob), b: (pa, oa)}

    def trial(cell):   # the grid with the swap, without copying it
        return moved.get(cell) or cells.get(cell)

    for cell, pid in ((a, pb), (b, pa)):
        nbrs = placed_neighbours(trial, cell)
        moved[cell] = (pid, min(range(4), key=lambda o: cost_against(cost, nbrs, pid, o)))
    before = neighbour_cost(cells.get, cost, a, pa, oa) + neighbour_cost(cells.get, cost, b, pb, ob)
    after = neighbour_cost(trial, cost, a, *moved[a]) + neighbour_cost(trial, cost, b, *moved[b])
    if abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1:   # their shared mating is in both sums: count it once
        before -= neighbour_cost({b: cells[b]}.get, cost, a, pa, oa)
        after -= neighbour_cost({b: moved[b]}.get, cost, a, *moved[a])
    return before - after, moved[a], moved[b]


def _best_swap(cells: dict, cost: PairCost, pairs, frame_cells: set):
    """The swap of one of ``pairs`` of cells that lowers the cost most: (gain, a, b, new a, new b), or None.
    A frame cell's piece swaps only with another frame cell's."""
    best = None
    for a, b in pairs:
        if (a in frame_cells) != (b in frame_cells):
            continue
        gain, na, nb = _swap_gain(cells, cost, a, b)
        if gain > 1e-12 and (best is None or gain > best[0]):
            best = (gain, a, b, na, nb)
    return best


def _far_swaps(cells: dict, cost: PairCost, frame_cells: set, count: int, most: int) -> int:
    """Swap interior pieces at any distance among the ``count`` cells whose matings cost most (per placed
    neighbour), best gain first, at most ``most`` times, in place; returns the swaps made.  Alike shapes can
    put two pieces far apart in each other's cells with no dear mating to show it."""
    def per_neighbour(cell: tuple[int, int]) -> float:
        return neighbour_cost(cells.get, cost, cell, *cells[cell]) / max(1, len(placed_neighbours(cells.get, cell)))

    swaps = 0
    while swaps < most:
        worst = sorted((c for c in cells if c not in frame_cells), key=per_neighbour, reverse=True)[:count]
        if not _made(cells, _best_swap(cells, cost, itertools.combinations(sorted(worst), 2), frame_cells)):
            break
        swaps += 1
    return swaps


def _cycle_gain(cells: dict, cost: PairCost, ring: tuple) -> tuple[float, dict]:
    """What moving the piece of each cell of ``ring`` to the next cell (the last to the first), each turned its
    best way, saves of the total mating cost: (gain, the new cells of the ring)."""
    moved = {ring[(k + 1) % len(ring)]: cells[cell] for k, cell in enumerate(ring)}

    def trial(cell):
        return moved.get(cell) or cells.get(cell)

    for cell in ring:
        pid = moved[cell][0]
        nbrs = placed_neighbours(trial, cell)
        moved[cell] = (pid, min(range(4), key=lambda o: cost_against(cost, nbrs, pid, o)))
    return _seams_cost(cells.get, cost, set(ring)) - _seams_cost(trial, cost, set(ring)), moved


def cycle_moves(cells: dict, cost: PairCost, cap: float, count: int = 16, most: int = 24) -> int:
    """Move three pieces round among the ``count`` cells beside the dearest matings at ``cap`` or over, the best
    gain first, while the total cost drops (at most ``most`` times), in place; returns the moves made.

    A piece whose flat side vision missed reads as interior, one with a side misread as flat as an edge piece;
    placed in each other's kind of cell, they push an edge piece out of its cell, and the swaps of two, which keep
    frame cells' pieces among themselves, cannot put the three back.  A frame cell may take any piece here:
    ``cost`` must cap a mating that cannot be (a flat side inside) at ``cap``, so that such a move can pay.

    Parameters
    ----------
    cells : dict
        (row, col) -> (piece, orientation), changed in place.
    cost : PairCost
        Capped at ``cap`` (:class:`CappedCost`).
    cap : float
        The matings costing this or more point at the cells tried, in the scores' units.
    count, most : int
        How many of those cells are tried (every ring of three of them, both ways), and how many moves made
        at most.

    Returns
    -------
    int
        The moves made.
    """
    made = 0
    while made < most:
        edges = [(v, a[0], b[0]) for a, b, _ in adjacent_matings(cells) if (v := cost(a, b)) >= cap]
        where = {pid: cell for cell, (pid, _) in cells.items()}
        near: list = []
        for _, x, y in sorted(edges, key=lambda e: -e[0]):   # the dearest first
            near += [where[p] for p in (x, y) if where[p] not in near]
        near = sorted(near[:count])
        best = None
        for trio in itertools.combinations(near, 3):
            for ring in (trio, trio[::-1]):
                gain, moved = _cycle_gain(cells, cost, ring)
                if gain > 1e-9 and (best is None or gain > best[0]):
                    best = (gain, moved)
        if best is None:
            break
        cells.update(best[1])
        made += 1
    return made


def _made(cells: dict, best) -> bool:
    """Make the swap ``best`` (of :func:`_best_swap`) in ``cells``, in place; False when there is none."""
    if best is None:
        return False
    _, a, b, na, nb = best
    cells[a], cells[b] = na, nb
    return True


def _near_pairs(cells: dict, reach: int) -> list:
    """Every pair of placed cells at most ``reach`` steps apart along rows and columns (Manhattan), each once."""
    out = []
    for r, c in cells:
        for dr in range(reach + 1):
            for dc in range(dr - reach, reach - dr + 1):
                if (dr, dc) > (0, 0) and (r + dr, c + dc) in cells:
                    out.append(((r, c), (r + dr, c + dc)))
    return out


def _fit(cells: dict, cost: PairCost, cell: tuple[int, int], pid: int, cache: dict) -> tuple[float, int]:
    """(cost, turn) of piece ``pid`` at ``cell``, turned its best way, against the placed neighbours there;
    ``cache`` holds them by cell, then piece."""
    at = cache.setdefault(cell, {})
    if pid not in at:
        nbrs = placed_neighbours(cells.get, cell)
        at[pid] = min((cost_against(cost, nbrs, pid, o), o) for o in range(4))
    return at[pid]


def _near_gain(cells: dict, cost: PairCost, a: tuple[int, int], b: tuple[int, int], cache: dict, here: dict):
    """:func:`_swap_gain` for cells ``a`` and ``b`` ``reach`` apart; for two cells not side by side the two
    moves are apart, each piece's best turn at its new cell is looked up in ``cache`` and each cell's cost now
    in ``here``."""
    if abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1:
        return _swap_gain(cells, cost, a, b)
    (pa, _), (pb, _) = cells[a], cells[b]
    for x in (a, b):
        if x not in here:
            here[x] = neighbour_cost(cells.get, cost, x, *cells[x])
    (ca, oa), (cb, ob) = _fit(cells, cost, a, pb, cache), _fit(cells, cost, b, pa, cache)
    return here[a] + here[b] - ca - cb, (pb, oa), (pa, ob)


def _near_swaps(cells: dict, cost: PairCost, frame_cells: set, reach: int, most: int) -> int:
    """Swap pieces ``reach`` apart or nearer, best gain first, at most ``most`` times, in place; what a cell
    costs, and what each piece would there, is worked out again only round a swap.  Returns the swaps made."""
    pairs = [p for p in _near_pairs(cells, reach) if (p[0] in frame_cells) == (p[1] in frame_cells)]
    cache: dict = {}
    here: dict = {}
    swaps = 0
    while swaps < most and pairs:
        gain, na, nb, a, b = max((_near_gain(cells, cost, x, y, cache, here) + (x, y) for x, y in pairs),
                                 key=lambda g: g[0])
        if gain <= 1e-12:
            break
        cells[a], cells[b] = na, nb
        swaps += 1
        for x in (a, b):
            for dr, dc in ((0, 0), (1, 0), (-1, 0), (0, 1), (0, -1)):
                cache.pop((x[0] + dr, x[1] + dc), None)
                here.pop((x[0] + dr, x[1] + dc), None)
    return swaps


BLOCKS = ((1, 2), (2, 1), (2, 2))   # (rows, cols) of the blocks the swap repair also swaps whole


def _block(cell: tuple[int, int], shape: tuple[int, int]) -> list:
    return [(cell[0] + dr, cell[1] + dc) for dr in range(shape[0]) for dc in range(shape[1])]


def _seams_cost(get, cost: PairCost, cells: set) -> float:
    """The mating cost of every placed seam with a cell of ``cells`` on either side, each once."""
    total = 0.0
    for r, c in cells:
        here = get((r, c))
        if here is None:
            continue
        for direction, (dr, dc) in STEP.items():
            other = (r + dr, c + dc)
            there = get(other)
            if there is not None and (other not in cells or (r, c) < other):
                total += cost((here[0], facing(here[1], direction)), (there[0], facing(there[1], OPPOSITE[direction])))
    return total


def _block_gain(cells: dict, cost: PairCost, a: list, b: list) -> tuple[float, dict]:
    """What swapping the pieces of blocks ``a`` and ``b`` (cell lists of one shape, apart) saves of the total
    mating cost, each piece in the blocks and beside them then turned its best way (twice round, in order);
    and the cells that change."""
    moved = {**{x: cells[y] for x, y in zip(a, b)}, **{y: cells[x] for x, y in zip(a, b)}}

    def get(x):
        return moved.get(x) or cells.get(x)

    ring = sorted({(r + dr, c + dc) for r, c in moved for dr, dc in STEP.values()} | set(moved))
    ring = [x for x in ring if x in cells]
    for _ in range(2):
        for x in ring:
            pid = get(x)[0]
            nbrs = placed_neighbours(get, x)
            moved[x] = (pid, min(range(4), key=lambda o: cost_against(cost, nbrs, pid, o)))
    region = set(ring)
    return _seams_cost(cells.get, cost, region) - _seams_cost(get, cost, region), moved


class CappedCost:
    """A :class:`PairCost` whose matings cost at most ``cap``; everything else is the cost's own."""

    def __init__(self, cost: PairCost, cap: float):
        self._cost, self._cap = cost, cap

    def __call__(self, a, b) -> float:
        return min(self._cost(a, b), self._cap)

    def __getattr__(self, name):
        return getattr(self._cost, name)

    @classmethod
    def of(cls, cost: PairCost, cap: float) -> PairCost:
        """A capped ``cost``, typed as the :class:`PairCost` it stands in for (it answers the same calls)."""
        return cast(PairCost, cls(cost, cap))


def _dear_cells(cells: dict, cost: PairCost, doubt: float = 3.0) -> set:
    """The cells on either side of a placed mating over ``doubt`` median best scores."""
    where = {pid: cell for cell, (pid, _) in cells.items()}
    return {where[side[0]] for a, b, _ in adjacent_matings(cells) if cost(a, b) > doubt * cost.median_best
            for side in (a, b)}


def _block_pairs(cells: dict, reach: int, near: set, frame_cells: set | frozenset = frozenset()) -> list:
    """Pairs of blocks (:data:`BLOCKS`) of placed cells, apart, their top-left cells at most ``reach`` + 1 rows
    and columns apart (for 2 x 2 blocks ``reach`` + 2), one of them with a cell in ``near``, each pair once;
    each cell of one block and the cell it trades with in the other both in ``frame_cells`` or both not."""
    out = []
    for shape in BLOCKS:
        span = reach + max(shape) - 1
        for cell in cells:
            a = _block(cell, shape)
            if not all(x in cells for x in a):
                continue
            for dr in range(span + 1):
                for dc in range(-span, span + 1):
                    if (dr, dc) <= (0, 0) or (dr < shape[0] and abs(dc) < shape[1]):
                        continue
                    b = _block((cell[0] + dr, cell[1] + dc), shape)
                    if (all(x in cells for x in b) and near.intersection(a + b)
                            and all((x in frame_cells) == (y in frame_cells) for x, y in zip(a, b))):
                        out.append((a, b))
    return out


def block_swaps(cells: dict, cost: PairCost, reach: int, most: int, max_dear: int = 60, doubt: float = 3.0,
                cap: float | None = None, frame_cells: set | frozenset = frozenset()) -> int:
    """Swap blocks of pieces (two side by side, or 2 x 2; :data:`BLOCKS`) near the dear matings while the total
    mating cost drops, the best swap first, at most ``most`` times, in place, and turn the pieces round them
    their best way: alike shapes can put two such blocks in each other's place, where moving one piece only
    costs more.  A mating is dear over ``doubt`` median best scores; a grid with more than ``max_dear`` cells
    beside dear matings is scrambled beyond such moves: left as it is.  With ``cap``, each mating counts at most
    that much in a swap's gain.  A piece of ``frame_cells`` moves only to another of them, as in the pair swaps.
    Returns the number of swaps."""
    gain_cost = cost if cap is None else CappedCost.of(cost, cap)
    swaps = 0
    while swaps < most:
        dear = _dear_cells(cells, cost, doubt)
        if not dear or len(dear) > max_dear:
            break
        near = {(r + dr, c + dc) for r, c in dear for dr in (-1, 0, 1) for dc in (-1, 0, 1)}
        best = max((_block_gain(cells, gain_cost, a, b) for a, b in _block_pairs(cells, reach, near, frame_cells)),
                   key=lambda g: g[0], default=(0.0, {}))
        if best[0] <= 1e-12:
            break
        cells.update(best[1])
        swaps += 1
    return swaps


def _dearest_frame_cells(cells: dict, cost: PairCost, frame_cells: set, most: int) -> list:
    """The ``most`` frame cells whose pieces cost most against their placed neighbours, sorted by cell."""
    framed = [c for c in frame_cells if c in cells]
    framed.sort(key=lambda c: -neighbour_cost(cells.get, cost, c, *cells[c]))
    return sorted(framed[:most])


def repair_by_swaps(cells: dict, cost: PairCost, frame_cells: set, max_rounds: int = 20,
                    worst_fraction: float = 0.1, max_suspects: int = 60, reach: int = 0,
                    doubt: float = 3.0, far_count: int = 24) -> tuple[dict, int]:
    """Swap pieces (and turn them) between cells while the total mating cost drops.

    Only pieces next to the worst matings (among the costliest
    ``worst_fraction``, those over three times the median, impossible ones
    included; at most ``max_suspects`` cells) are tried, all pairs of them,
    each in its best orientation.  The pieces of ``frame_cells`` swap only among
    themselves, and when no suspect swap gains, every pair of the ``max_suspects``
    frame cells dearest against their neighbours is tried: the frame cycle is
    cheapest along the frame alone, and its seams with the interior can show two
    of its pieces in each other's place.  Then every pair of cells at most
    ``reach`` steps apart along rows and columns is tried (0: none): with alike
    shapes two pieces can sit in each other's cells with no dear mating to point
    at them; and while a mating is dear (over ``doubt`` median best scores),
    blocks of pieces near it are swapped (:func:`block_swaps`).  In these two
    passes a mating costs at most ``doubt`` median best scores.  Then pairs of the
    ``far_count`` interior pieces whose matings cost most are tried at any distance
    (:func:`_far_swaps`), and three pieces beside matings at that cap moved round (:func:`cycle_moves`).
    Returns the new cells and the number of swaps made.
    """
    cells = dict(cells)
    swaps = 0
    for _ in range(3):   # the near and block swaps can make a frame swap pay, and again
        swaps += _pair_swaps(cells, cost, frame_cells, max_rounds, worst_fraction, max_suspects)
        if reach <= 0:
            break
        # a side vision misread mates nowhere: capped, its matings that cannot be do not pull pieces round it
        cap = doubt * cost.median_best
        capped = CappedCost.of(cost, cap)
        near = _near_swaps(cells, capped, frame_cells, reach, max_rounds)
        near += block_swaps(cells, cost, reach, max_rounds, max_suspects, doubt, cap, frame_cells)
        near += _far_swaps(cells, capped, frame_cells, far_count, max_rounds)
        near += cycle_moves(cells, capped, cap, most=max_rounds)
        swaps += near
        if not near:
            break
    return cells, swaps


def _pair_swaps(cells: dict, cost: PairCost, frame_cells: set, rounds: int, worst_fraction: float,
                max_suspects: int) -> int:
    """:func:`repair_by_swaps`' swaps of suspects and of frame pieces, in place; returns how many."""
    swaps = 0
    for _ in range(rounds):
        suspects = _swap_suspects(cells, cost, worst_fraction, max_suspects)
        best = _best_swap(cells, cost, itertools.combinations(suspects, 2), frame_cells)
        if best is None:
            # pairs of frame pieces: a wrong pair there may cost no more than alike true seams
            dearest = _dearest_frame_cells(cells, cost, frame_cells, max_suspects)
            best = _best_swap(cells, cost, itertools.combinations(dearest, 2), frame_cells)
        if not _made(cells, best):
            break
        swaps += 1
    return swaps
