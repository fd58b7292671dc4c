"""The grid grown surest first: one piece at a time, where the matings tell most.

Beyond the paper, whose interior is filled by a beam search in a fixed order from the frame (II-C).  On a
large pictured puzzle whose matings are often unsure (on atsmon-varon-572 the true mate is a side's best
candidate for 0.54 of the sides), a wrong piece early in that order misleads every cell after it.  Here, as
in Paikin and Tal's greedy placer ("Solving multiple square jigsaw puzzles with missing pieces", CVPR 2015),
the piece placed next is the one surest of its cell: of every free cell beside the placed pieces, the
cheapest piece and turn against its placed neighbours, taken where that cost is lowest against the next
cheapest piece's there.

A mating's cost is capped, so that one that cannot be (a tab against a tab, a pair the pre-filters left
out) costs as much as a poor one: vision misreads a few sides of every large real set, and their true
matings then look impossible.  Flat sides bound the grid: once a piece turns a flat side up at row r no
piece goes above r, a side that is no flat side never faces a bound, and two opposite bounds lie as far
apart as a side of the grid.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .interior import adjacent_matings
from .sides import BIG, OPPOSITE, STEP, PairCost

__all__ = ["side_cost_matrix", "rival_normalised", "starts", "greedy_cells"]

_TRIED = 3   # pieces tried per free cell, cheapest first, when the cheapest breaks a bound


def side_cost_matrix(ids: list[int], cost: PairCost) -> tuple[np.ndarray, np.ndarray]:
    """Every side's mating cost against every other, as one matrix.

    Parameters
    ----------
    ids : list of int
        The pieces, in the order of the matrix.
    cost : PairCost
        Its scores (the verification loop's feedback included).

    Returns
    -------
    M : ndarray (4 n, 4 n) float32
        ``M[4 i + k, 4 j + l]``: side k of piece ``ids[i]`` against side l of ``ids[j]``; inf where the two
        cannot mate (flat, tab against tab, left out by the pre-filters).
    flat : ndarray (n, 4) bool
        The flat sides.
    """
    pos = {pid: i for i, pid in enumerate(ids)}
    t = cost.table
    row = np.array([4 * pos[int(p)] + int(s) if int(p) in pos else -1 for p, s in zip(t.piece, t.side)], int)
    m = np.full((4 * len(ids), 4 * len(ids)), np.inf, np.float32)
    tabs = np.flatnonzero((cost.tab_pos >= 0) & (row >= 0))
    blanks = np.flatnonzero((cost.blank_pos >= 0) & (row >= 0))
    if cost.dense is not None:
        block = cost.dense[np.ix_(cost.tab_pos[tabs], cost.blank_pos[blanks])].astype(np.float32)
        a, b = row[tabs], row[blanks]
        m[np.ix_(b, a)] = np.minimum(m[np.ix_(b, a)], block.T)   # either-kind sides: both ways round
        m[np.ix_(a, b)] = np.minimum(m[np.ix_(a, b)], block)
    else:
        for (i, j), s in cost.sparse.items():
            if row[i] >= 0 and row[j] >= 0:
                m[row[i], row[j]] = m[row[j], row[i]] = min(m[row[i], row[j]], s)
    for side, mate in cost.confirmed.items():   # verified (Fig. 1): every other mating of the side is out
        if side[0] in pos:
            s = 4 * pos[side[0]] + side[1]
            keep = m[s, 4 * pos[mate[0]] + mate[1]] if mate[0] in pos else np.inf
            m[s, :] = m[:, s] = np.inf
            if mate[0] in pos:
                m[s, 4 * pos[mate[0]] + mate[1]] = m[4 * pos[mate[0]] + mate[1], s] = keep
    for (x, y), value in cost.overrides.items():
        if x[0] in pos and y[0] in pos:
            m[4 * pos[x[0]] + x[1], 4 * pos[y[0]] + y[1]] = m[4 * pos[y[0]] + y[1], 4 * pos[x[0]] + x[1]] = \
                value if value < BIG else np.inf
    flat = np.array([[k == "flat" for k in cost.kinds[pid]] for pid in ids], bool).reshape(len(ids), 4)
    return m, flat


def rival_normalised(m: np.ndarray) -> np.ndarray:
    """Each mating's cost over the geometric mean of its two sides' second best costs.

    A mating is then cheap only where neither side has a close rival: Paikin and Tal's (CVPR 2015)
    dissimilarity over the second best, made symmetric.  On a puzzle whose scores run higher in one region
    than another (plain print against detailed), raw costs steer the placer to the easy region's matings;
    over their rivals, the sure matings of every region compare alike.

    Parameters
    ----------
    m : ndarray (4 n, 4 n)
        As :func:`side_cost_matrix` returns it (inf: cannot mate).

    Returns
    -------
    ndarray (4 n, 4 n) float32
        ``m[a, b] / sqrt(s_a s_b)``, ``s`` each side's second best cost (its best where it has one candidate,
        1 where none); inf where ``m`` is.
    """
    if m.shape[1] < 2:
        return m.astype(np.float32)
    two = np.partition(m, 1, axis=1)[:, :2]
    second = np.where(np.isfinite(two[:, 1]), two[:, 1], np.where(np.isfinite(two[:, 0]), two[:, 0], 1.0))
    scale = np.sqrt(np.maximum(second, 1e-12)).astype(np.float32)
    out = m.astype(np.float32) / scale[:, None]   # one copy: the matrix takes 32 (4 n)^2 bits
    out /= scale[None, :]
    return out


def median_best(m: np.ndarray) -> float:
    """The median of each side's best cost, over the sides that mate any (1.0 when none does)."""
    best = m.min(axis=1) if m.size else np.zeros(0)
    best = best[np.isfinite(best)]
    return float(np.median(best)) if best.size else 1.0


def _best_sides(m: np.ndarray) -> np.ndarray:
    """Each side's best candidate in the matrix (-1: it mates none)."""
    return np.where(np.isfinite(m).any(axis=1), np.argmin(m, axis=1), -1)


def starts(m: np.ndarray, flat: np.ndarray, k: int) -> list[int]:
    """The ``k`` first pieces to grow from: interior ones with the most sides that are their best candidate's
    best, in the matrix's order on a tie."""
    best = _best_sides(m)
    mutual = (best >= 0) & (best[np.maximum(best, 0)] == np.arange(len(best)))
    score = mutual.reshape(-1, 4).sum(axis=1) - 5 * flat.any(axis=1)
    return [int(i) for i in np.argsort(-score, kind="stable")[:k]]


class _Growth:
    """The growing grid: cells, the pieces left, the bounds the flat sides set, each free cell's costs."""

    def __init__(self, capped: np.ndarray, flat: np.ndarray, rows: int, cols: int):
        self.n = len(flat)
        self.m = capped                          # the matrix at the cap, shared by every growth of one call
        self.rows, self.cols = rows, cols
        # facing_flat[i, o, k]: piece i turned o shows a flat side towards direction k
        self.facing_flat = np.stack([np.roll(flat, -o, axis=1) for o in range(4)], axis=1)
        self.free = np.ones(self.n, bool)
        self.cells: dict[tuple[int, int], tuple[int, int]] = {}
        self.bound: dict[int, int] = {}          # direction -> the row or column no piece goes beyond
        self.extent = [0, 0, 0, 0]               # the placed cells' least / most row, least / most column
        self.costs: dict[tuple[int, int], tuple[np.ndarray, np.ndarray, int]] = {}

    def place(self, cell: tuple[int, int], i: int, o: int) -> None:
        r, c = cell
        if not self.cells:
            self.extent = [r, r, c, c]
        self.cells[cell] = (i, o)
        self.free[i] = False
        self.extent = [min(self.extent[0], r), max(self.extent[1], r), min(self.extent[2], c), max(self.extent[3], c)]
        for k in range(4):
            if self.facing_flat[i, o, k]:
                self.bound[k] = _coord(cell, k)
            dr, dc = STEP[k]
            self.costs.pop((r + dr, c + dc), None)
        for per, _, _ in self.costs.values():
            per[i] = np.inf

    def _fits_grid(self, r: int, c: int) -> bool:
        lo_r, hi_r, lo_c, hi_c = self.extent
        h, w = max(hi_r, r) - min(lo_r, r) + 1, max(hi_c, c) - min(lo_c, c) + 1
        if not ((h <= self.rows and w <= self.cols) or (h <= self.cols and w <= self.rows)):
            return False
        return all((_coord((r, c), k) - b) * _sign(k) <= 0 for k, b in self.bound.items())

    def free_cells(self) -> list[tuple[int, int]]:
        out = set()
        for r, c in self.cells:
            for dr, dc in STEP.values():
                cell = (r + dr, c + dc)
                if cell not in self.cells and self._fits_grid(*cell):
                    out.add(cell)
        return sorted(out)

    def cell_costs(self, cell: tuple[int, int]) -> tuple[np.ndarray, np.ndarray, int]:
        """Each piece's least cost at ``cell`` over its turns (inf: taken, or a flat side against a
        neighbour), the turn giving it, and how many neighbours it has."""
        if cell not in self.costs:
            total, ok, n = np.zeros((self.n, 4), np.float32), np.ones((self.n, 4), bool), 0
            for k, (dr, dc) in STEP.items():
                nb = self.cells.get((cell[0] + dr, cell[1] + dc))
                if nb is None:
                    continue
                j, oj = nb
                against = self.m[:, 4 * j + (oj + OPPOSITE[k]) % 4].reshape(self.n, 4)
                total += against[:, (np.arange(4) + k) % 4]
                ok &= ~self.facing_flat[:, :, k]
                n += 1
            total = np.where(ok & self.free[:, None], total, np.inf)
            self.costs[cell] = (total.min(axis=1), total.argmin(axis=1), n)
        return self.costs[cell]

    def allowed(self, cell: tuple[int, int], i: int, o: int) -> bool:
        """Whether piece ``i`` turned ``o`` keeps the bounds at ``cell``: each flat side towards a bound (or a
        new one as far from the opposite bound as a side of the grid, nothing placed beyond it), no other side
        towards one."""
        for k in range(4):
            at, b, far = _coord(cell, k), self.bound.get(k), self.bound.get(OPPOSITE[k])
            if self.facing_flat[i, o, k]:
                edge = self.extent[{3: 0, 1: 1, 0: 2, 2: 3}[k]]
                if (b is not None and b != at) or (at - edge) * _sign(k) < 0:
                    return False
                if b is None and far is not None and abs(at - far) + 1 not in (self.rows, self.cols):
                    return False
            elif b == at or (far is not None and abs(at + _sign(k) - far) + 1 > max(self.rows, self.cols)):
                return False
        return True


def _coord(cell: tuple[int, int], direction: int) -> int:
    """The cell's row (towards the top or bottom) or column (left or right)."""
    return cell[1] if direction in (0, 2) else cell[0]


def _sign(direction: int) -> int:
    """+1 where ``direction`` runs to larger rows or columns (bottom, right), -1 else."""
    return 1 if direction in (1, 2) else -1


def _surest(g: _Growth) -> tuple[tuple[int, int], int, int] | None:
    """The (cell, piece, turn) to place next: least cost over the next cheapest piece's at that cell, more
    neighbours first on a tie; None when no free cell takes any piece."""
    best = None
    for cell in g.free_cells():
        per, turn, n = g.cell_costs(cell)
        order = np.argsort(per, kind="stable")[: _TRIED + 1]
        for rank, i in enumerate(order[:_TRIED]):
            if not np.isfinite(per[i]):
                break
            if g.allowed(cell, int(i), int(turn[i])):
                other = per[order[1]] if rank == 0 and len(order) > 1 else per[order[0]]
                key = (float(per[i] / max(other, 1e-12)), -n, float(per[i]), cell)
                if best is None or key < best[0]:
                    best = (key, cell, int(i), int(turn[i]))
                break
    return None if best is None else best[1:]


def _grown(g: _Growth) -> _Growth:
    """``g`` grown one surest piece at a time until no free cell takes a piece."""
    while g.free.any():
        step = _surest(g)
        if step is None:
            break
        g.place(*step)
    return g


def _mutual_links(cells: dict, best: np.ndarray) -> list[tuple[tuple[int, int], tuple[int, int]]]:
    """The placed matings whose two sides are each other's best candidate (``best``: each side's, -1 none), as
    pairs of cells."""
    where = {i: cell for cell, (i, _) in cells.items()}
    return [(where[a[0]], where[b[0]]) for a, b, _ in adjacent_matings(cells)
            if best[4 * a[0] + a[1]] == 4 * b[0] + b[1] and best[4 * b[0] + b[1]] == 4 * a[0] + a[1]]


def _segments(cells: dict, links: list, least: int) -> dict:
    """The cells of the parts that mutual best matings (``links``) hold together, those of ``least`` pieces or
    more."""
    index = {cell: k for k, cell in enumerate(cells)}
    a = [index[x] for x, _ in links]
    b = [index[y] for _, y in links]
    graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(len(cells), len(cells)))
    _, label = connected_components(graph, directed=False)
    size = np.bincount(label, minlength=1)
    return {cell: cells[cell] for cell, k in index.items() if size[label[k]] >= least}


def greedy_cells(m: np.ndarray, flat: np.ndarray, rows: int, cols: int, cap: float, start: int | None = None,
                 regrow: int = 2, segment: int = 20) -> dict:
    """The grid grown surest first from the matrix of :func:`side_cost_matrix`.

    The pieces placed last are placed where little is left to choose, and many are wrong.  So the grid is
    grown again (``regrow`` times at most, while that gives more mutual best matings) from its parts that
    mutual best matings hold together, of ``segment`` pieces or more, the rest placed again around them, as
    in Paikin and Tal's placer.

    Parameters
    ----------
    m, flat : ndarray
        As :func:`side_cost_matrix` returns them.
    rows, cols : int
        The grid (either way round: the pieces' flat sides tell which).
    cap : float
        A mating costs at most this (a mating that cannot be too), in the scores' units.
    start : int, optional
        The piece placed first (index into ``flat``); by default the first of :func:`starts`.
    regrow, segment : int
        How often the grid is grown again at most, and the least part kept.

    Returns
    -------
    dict
        (row, col) -> (index into ``flat``, orientation as :func:`jigsolve.assemble.sides.facing` takes it), the
        least row and column 0; the pieces no free cell took are left out.
    """
    capped = np.minimum(m, np.float32(cap))
    g = _Growth(capped, flat, rows, cols)
    if not g.n:
        return {}
    g.place((0, 0), starts(m, flat, 1)[0] if start is None else start, 0)
    g = _grown(g)
    best = _best_sides(m)
    links = _mutual_links(g.cells, best)
    for _ in range(regrow):
        kept = _segments(g.cells, links, segment)
        if not kept or len(kept) == len(g.cells):
            break
        again = _Growth(capped, flat, rows, cols)
        for cell, (i, o) in kept.items():
            again.place(cell, i, o)
        again = _grown(again)
        more = _mutual_links(again.cells, best)
        if len(more) <= len(links):
            break
        g, links = again, more
    r0, c0 = g.extent[0], g.extent[2]
    return {(r - r0, c - c0): v for (r, c), v in g.cells.items()}
