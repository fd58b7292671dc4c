"""How sure the solver is of each placed mating and of each puzzle (issue 25, beyond the paper).

Two signs, both read from what the matching and the grid already hold: a mating's **margin** (the next-best
candidate of each of its two sides, over the mating's own cost: above 1 when each side's best is the other)
and the 2 x 2 **loops** of the grid that close (the poses through the two ways round a block agree, see
:func:`.interior.loop_closure`).
"""

from __future__ import annotations

import numpy as np

from ..match import Candidates
from .interior import adjacent_matings, loop_closure, loop_unit
from .sides import BIG, PairCost


def best_other(cand: Candidates, index: dict, side: tuple[int, int], mate: tuple[int, int]) -> float:
    """The score of ``side``'s best candidate other than ``mate`` (the matching stage's, II-B 7); inf when it
    has none."""
    i, j = index.get(side), index.get(mate)
    if i is None:
        return float("inf")
    return float(next((score for k, score in cand.for_side(i)[:2] if k != j), np.inf))


def placed_mates(cells: dict) -> dict:
    """(piece, side) -> the (piece, side) it is placed against, both ways, for every adjacent pair of ``cells``."""
    out = {}
    for a, b, _ in adjacent_matings(cells):
        out[a], out[b] = b, a
    return out


def blocking_pair(cand: Candidates, cost: PairCost, mates: dict, a: tuple[int, int], b: tuple[int, int],
                  look: int = 5) -> bool:
    """Whether a side of the placed mating ``a``-``b`` and one of its ``look`` best candidates would rather mate
    each other: the candidate costs less with that side than the mating does and than its own (a side left
    free, or of a piece left out, has none).  A grid without such pairs is a stable matching of its sides: a
    dear mating in it is the best its sides can do, a sign of a misread or ambiguous side, not of a misplaced
    one.

    Parameters
    ----------
    cand : Candidates
    cost : PairCost
    mates : dict
        :func:`placed_mates` of the grid.
    a, b : (piece, side)
    look : int
        Candidates of each side looked at, best first.

    Returns
    -------
    bool
    """
    return _side_blocked(cand, cost, mates, a, b, look) or _side_blocked(cand, cost, mates, b, a, look)


def _side_blocked(cand: Candidates, cost: PairCost, mates: dict, side: tuple[int, int], mate: tuple[int, int],
                  look: int) -> bool:
    """:func:`blocking_pair` for ``side`` alone."""
    i = cost.index.get(side)
    if i is None:
        return False
    here = cost(side, mate)
    t = cand.table
    for k, _ in cand.for_side(i)[:look]:
        other = (int(t.piece[k]), int(t.side[k]))
        if other == mate:
            continue
        c = cost(side, other)
        theirs = mates.get(other)
        if c < here and (theirs is None or c < cost(other, theirs)):
            return True
    return False


def side_margin(cand: Candidates, index: dict, side: tuple[int, int], mate: tuple[int, int], cost: float) -> float:
    """The score of ``side``'s best candidate other than ``mate``, over ``cost`` (the mating's).

    Parameters
    ----------
    cand : Candidates
        The matching stage's candidates (II-B 7), each side's best first.
    index : dict
        (piece, side) -> the side's index in ``cand.table``.
    side, mate : (piece, side)
    cost : float
        The mating's cost (the pair score, in the same units).

    Returns
    -------
    float
        Above 1 when ``mate`` is ``side``'s best; inf when ``side`` has no other candidate (or the mating
        costs nothing).
    """
    return best_other(cand, index, side, mate) / cost if cost > 0 else float("inf")


def _blocks(cells: dict, cost: PairCost, unit: float) -> dict:
    """Every full 2 x 2 block by its top-left cell: its loop-closure error in median best scores (inf when one
    of its four matings cannot be: no pose goes round it)."""
    out = {}
    for (r, c), (pid, o) in cells.items():
        block = [(r + dr, c + dc) for dr, dc in ((0, 0), (0, 1), (1, 0), (1, 1))]
        if not all(x in cells for x in block):
            continue
        square = {x: cells[x] for x in block}
        if any(cost(a, b) >= BIG for a, b, _ in adjacent_matings(square)):
            out[(r, c)] = float("inf")
            continue
        err, _ = loop_closure(cells.get, cost, (r, c), pid, o, ((1, 1),))
        out[(r, c)] = err * unit / cost.median_best
    return out


def puzzle_confidence(cells: dict, cost: PairCost, cand: Candidates, doubt: float = 3.0) -> dict:
    """Each placed mating's cost, margin and closed loops, and the puzzle's summary of them.

    Parameters
    ----------
    cells : dict
        (row, col) -> (piece, orientation) of one puzzle.
    cost : PairCost
    cand : Candidates
    doubt : float
        A mating over this many median best scores is dear; a block whose loop error is over it is open.

    Returns
    -------
    dict
        ``matings``: per adjacent pair, the two sides ``a``, ``b`` as [piece, side], ``cost`` in median best
        scores (null for a mating that cannot be), ``margin`` (the lower of its two sides'), ``loops`` as
        [closed, blocks] of the 2 x 2 blocks holding it, for a dear one ``blocked`` (:func:`blocking_pair`); and
        the puzzle's ``matings`` count, ``sure`` (share with a margin over 1 and every loop closed), ``dear``
        (of them ``blocked``) and ``impossible`` counts, ``loops_closed`` as [closed, blocks].
    """
    index = cost.index
    unit = loop_unit(cost)
    blocks = _blocks(cells, cost, unit)
    where = {pid: cell for cell, (pid, _) in cells.items()}
    rows, sure, dear, impossible = [], 0, 0, 0
    mates = placed_mates(cells)
    for a, b, _ in adjacent_matings(cells):
        c = cost(a, b)
        (ra, ca), (rb, cb) = where[a[0]], where[b[0]]
        # the (one or two) blocks holding both cells, by their top-left cells
        tops = {(min(ra, rb) - dr, min(ca, cb) - dc) for dr in (0, 1) for dc in (0, 1)}
        held = [blocks[t] for t in tops if t in blocks and _holds(t, (ra, ca), (rb, cb))]
        closed = sum(e <= doubt for e in held)
        margin = min(side_margin(cand, index, a, b, c), side_margin(cand, index, b, a, c)) if c < BIG else 0.0
        impossible += c >= BIG
        dear += doubt * cost.median_best < c < BIG
        sure += margin > 1.0 and closed == len(held)
        row = {"a": list(a), "b": list(b), "cost": round(c / cost.median_best, 3) if c < BIG else None,
               "margin": round(margin, 3) if np.isfinite(margin) else None, "loops": [closed, len(held)]}
        if doubt * cost.median_best < c < BIG:
            row["blocked"] = blocking_pair(cand, cost, mates, a, b)
        rows.append(row)
    n = len(rows)
    closed_all = sum(e <= doubt for e in blocks.values())
    return {"matings": rows, "count": n, "sure": round(sure / n, 4) if n else 1.0, "dear": dear,
            "blocked": sum(bool(r.get("blocked")) for r in rows), "impossible": impossible,
            "loops_closed": [closed_all, len(blocks)]}


def _holds(top: tuple[int, int], x: tuple[int, int], y: tuple[int, int]) -> bool:
    """Whether the 2 x 2 block with top-left cell ``top`` holds both cells ``x`` and ``y``."""
    inside = [top[0] <= r <= top[0] + 1 and top[1] <= c <= top[1] + 1 for r, c in (x, y)]
    return all(inside)
