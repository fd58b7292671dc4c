"""Frame assembly as an asymmetric travelling-salesman cycle (Burdea & Wolfson, II-C).

Walking clockwise round the frame, each frame piece has an "out" side (the
one ahead) and an "in" side (behind); M(i, j) is the score of i's out side
mating j's in side.  The frame is the cycle through all frame pieces that
minimises the sum of M.  It is solved exactly as an integer programme
(assignment constraints plus subtour cuts added as they are violated, with
SciPy's HiGHS) while that finishes in time, else by the paper's kind of
heuristic: nearest-neighbour tours improved by or-opt moves (Lin-style
segment moves that keep the direction, which an asymmetric cost needs).

The four corners split the cycle into runs; opposite runs of equal length
give the grid, rows x cols.
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from scipy.optimize import Bounds, LinearConstraint, milp
from scipy.sparse import coo_matrix, lil_matrix

from .sides import BIG, PairCost
from ..config import check_numbers


@dataclass(frozen=True)
class FrameConfig:
    """The frame cycle's solver: exact (integer programme with HiGHS) up to ``exact_limit`` pieces within
    ``exact_seconds``, else the nearest-neighbour heuristic improved by or-opt moves."""

    exact_limit: int = 400        # frame pieces up to which the integer programme is tried
    exact_seconds: float = 20.0   # time budget of the exact solver
    corner_exact_seconds: float = 2.0  # ... of each way round of the exact cycle with the corners held in place
    #                                    (the beam is the fallback: alike pieces can keep HiGHS busy for minutes)
    heuristic_starts: int = 20    # nearest-neighbour starts for the heuristic
    beam_kbest: int = 200         # partial cycles kept when the corners are held at a grid's places
    beam_max_kbest: int = 3200    # ... 4 times as many, up to this, while the best holds a mating that cannot be
                                  # (shining-500: 3200 finds a cycle of black border pieces that 200 and 800 miss)

    def __post_init__(self) -> None:
        check_numbers(self, at_least_one=("heuristic_starts", "beam_kbest"))


def frame_sides(flats: list[int]) -> tuple[int, int]:
    """(out side, in side) of a frame piece walked clockwise, from the indices of its flat sides.

    An edge piece with flat side f has its out side at f - 1 and its in side
    at f + 1 (sides counter-clockwise); a corner with flats f and f + 1 has
    them at f - 1 and f + 2.
    """
    if len(flats) == 1:
        f = flats[0]
        return (f - 1) % 4, (f + 1) % 4
    if len(flats) == 2:
        a, b = flats
        f = a if (a + 1) % 4 == b else b
        if (f + 1) % 4 not in flats:
            raise ValueError(f"flat sides {flats} are opposite: not a corner")
        return (f - 1) % 4, (f + 2) % 4
    raise ValueError(f"a frame piece has one or two flat sides, got {len(flats)}")


def frame_costs(frame: list[int], cost: PairCost) -> np.ndarray:
    """The frame's cost matrix (Burdea & Wolfson, II-C).

    Parameters
    ----------
    frame : list of int
        Frame piece ids.
    cost : PairCost

    Returns
    -------
    ndarray (n, n)
        M[i, j], the cost of frame piece i's side ahead (clockwise) mating frame piece j's side behind;
        BIG on the diagonal.
    """
    sides = {p: frame_sides(cost.flats(p)) for p in frame}
    n = len(frame)
    M = np.full((n, n), BIG)
    for a, pa in enumerate(frame):
        for b, pb in enumerate(frame):
            if a != b:
                M[a, b] = cost((pa, sides[pa][0]), (pb, sides[pb][1]))
    return M


def tour_cost(M: np.ndarray, tour: list[int]) -> float:
    """The cost of the closed tour ``tour`` over the cost matrix ``M`` (sum of M[i, next i])."""
    return float(sum(M[tour[i], tour[(i + 1) % len(tour)]] for i in range(len(tour))))


def _subtours(succ: np.ndarray) -> list[list[int]]:
    seen = np.zeros(len(succ), bool)
    out = []
    for s in range(len(succ)):
        if seen[s]:
            continue
        cyc, i = [], s
        while not seen[i]:
            seen[i] = True
            cyc.append(i)
            i = succ[i]
        out.append(cyc)
    return out


def solve_atsp_exact(M: np.ndarray, seconds: float = 20.0) -> list[int] | None:
    """Optimal cycle by integer programming with lazily added subtour cuts; None when out of time.

    Parameters
    ----------
    M : ndarray (n, n)
        Arc costs; the diagonal is ignored.
    seconds : float
        Time budget of SciPy's HiGHS.

    Returns
    -------
    list of int or None
        The cycle as a sequence of nodes from node 0, or None when the budget ran out.
    """
    n = len(M)
    if n <= 2:
        return list(range(n))
    found = cover_by_cycles(M, lambda cycle: "set" if len(cycle) < n else None, seconds)
    return None if found is None else found[0][0]


def cover_by_cycles(M: np.ndarray, cut, seconds: float = 20.0, leave: float | None = None
                    ) -> tuple[list[list[int]], list[int]] | None:
    """The cheapest cover of the nodes by cycles that ``cut`` accepts, by integer programming (HiGHS): the
    assignment problem, with a cut added for each rejected cycle, solved again until every cycle passes.

    Parameters
    ----------
    M : ndarray (n, n)
        Arc costs; the diagonal is ignored.
    cut : callable
        ``cut(cycle)`` for a cycle of two nodes or more, each cycle starting at its lowest node: None to
        accept it, ``"set"`` to forbid every cycle through exactly its nodes, ``"arcs"`` to forbid its arcs
        together (this order only).
    seconds : float
        Time budget of SciPy's HiGHS.
    leave : float, optional
        A node may be left out of every cycle at this cost (None: every node is in a cycle).

    Returns
    -------
    (cycles, left out) or None
        Node sequences, and the nodes left out; None when the budget ran out or no cover exists.
    """
    n = len(M)
    cost = np.where(np.isfinite(M), M, BIG).ravel().copy()
    diagonal = np.arange(n) * n + np.arange(n)
    cost[diagonal] = 0.0 if leave is None else leave
    assign = lil_matrix((2 * n, n * n))
    for i in range(n):
        for j in range(n):
            assign[i, i * n + j] = 1      # one successor
            assign[n + j, i * n + j] = 1  # one predecessor
    assign = assign.tocsr()
    upper = np.ones(n * n)
    if leave is None:
        upper[diagonal] = 0  # no self loops
    cut_rows: list[list[int]] = []
    cut_rhs: list[int] = []
    deadline = time.monotonic() + seconds
    while True:
        left = deadline - time.monotonic()
        if left <= 0:
            return None
        cons = [LinearConstraint(assign, 1, 1)]
        if cut_rows:
            C = lil_matrix((len(cut_rows), n * n))
            for k, idx in enumerate(cut_rows):
                C[k, idx] = 1
            cons.append(LinearConstraint(C.tocsr(), -np.inf, np.array(cut_rhs, float)))
        res = milp(cost, constraints=cons, integrality=np.ones(n * n), bounds=Bounds(0, upper),
                   options={"time_limit": max(1.0, left)})
        if res.x is None or res.status not in (0,):
            return None
        succ = np.argmax(res.x.reshape(n, n) > 0.5, axis=1)
        cycles = [_from_succ(succ, min(t)) for t in _subtours(succ) if len(t) > 1]
        alone = [int(i) for i in range(n) if succ[i] == i]
        added = 0
        for t in cycles:
            how = cut(t)
            if how == "set":   # at most |S| - 1 arcs inside the set
                cut_rows.append([i * n + j for i in t for j in t if i != j])
            elif how == "arcs":
                cut_rows.append([t[k] * n + t[(k + 1) % len(t)] for k in range(len(t))])
            if how is not None:
                cut_rhs.append(len(t) - 1)
                added += 1
        if not added:
            return cycles, alone


def _from_succ(succ: np.ndarray, start: int = 0) -> list[int]:
    tour, i = [int(start)], int(succ[start])
    while i != start:
        tour.append(i)
        i = int(succ[i])
    return tour


def solve_atsp_heuristic(M: np.ndarray, starts: int = 20, seed: int = 0) -> list[int]:
    """Nearest-neighbour tours from several starts, each improved by or-opt moves; the best.

    Parameters
    ----------
    M : ndarray (n, n)
        Arc costs.
    starts : int
        Nearest-neighbour tours started from different nodes.
    seed : int
        The random choice of the start nodes.

    Returns
    -------
    list of int
        The cheapest cycle found.
    """
    n = len(M)
    rng = np.random.default_rng(seed)
    best, best_cost = None, np.inf
    for s in rng.permutation(n)[: min(starts, n)]:
        tour = [int(s)]
        free = set(range(n)) - {int(s)}
        while free:
            i = tour[-1]
            j = min(free, key=lambda j: M[i, j])
            tour.append(j)
            free.remove(j)
        tour = _or_opt(M, tour)
        c = tour_cost(M, tour)
        if c < best_cost:
            best, best_cost = tour, c
    return best


def _or_opt(M: np.ndarray, tour: list[int]) -> list[int]:
    """Move segments of 1-3 pieces elsewhere (same direction) while the cycle gets cheaper."""
    n = len(tour)
    improved = True
    while improved:
        improved = False
        for length in (1, 2, 3):
            for i in range(n):
                seg = [tour[(i + k) % n] for k in range(length)]
                if length >= n - 1:
                    continue
                prev, nxt = tour[(i - 1) % n], tour[(i + length) % n]
                rest = [t for t in tour if t not in seg]
                gain_remove = M[prev, seg[0]] + M[seg[-1], nxt] - M[prev, nxt]
                best_pos, best_delta = None, -1e-12
                for p in range(len(rest)):
                    a, b = rest[p], rest[(p + 1) % len(rest)]
                    delta = M[a, seg[0]] + M[seg[-1], b] - M[a, b] - gain_remove
                    if delta < best_delta:
                        best_pos, best_delta = p, delta
                if best_pos is not None:
                    tour = rest[: best_pos + 1] + seg + rest[best_pos + 1:]
                    improved = True
                    break
            if improved:
                break
    return tour


@dataclass(frozen=True)
class Frame:
    """The frame cycle (piece ids, clockwise, starting at the top-left corner) and the grid it implies."""

    cycle: tuple[int, ...]
    rows: int
    cols: int
    cost: float
    exact: bool
    runs: tuple[int, ...]   # edge pieces between consecutive corners along the cycle


def corner_runs(cycle: list[int], corners: set[int]) -> tuple[tuple[int, ...], list[int]]:
    """Edge pieces between consecutive corners along a cycle, and the corners' positions in it."""
    pos = [i for i, p in enumerate(cycle) if p in corners]
    return tuple((pos[(k + 1) % 4] - pos[k] - 1) % len(cycle) for k in range(4)), pos


def rectangular(runs: tuple[int, ...]) -> bool:
    """True when opposite runs are equal: the frame of a rectangle of pieces."""
    return runs[0] == runs[2] and runs[1] == runs[3]


def frame_grid(cycle: list[int], corners: set[int]) -> tuple[int, int]:
    """rows <= cols of the grid a frame cycle through four corners gives, from its runs."""
    runs, _ = corner_runs(cycle, corners)
    R, C = sorted((runs[0] + 2, runs[1] + 2))
    return R, C


def runs_fit(runs: tuple[int, ...], rows: int, cols: int) -> bool:
    """True when the runs are those of a rows x cols frame: opposite runs equal, the right lengths."""
    return rectangular(runs) and sorted(runs) == sorted([rows - 2, cols - 2] * 2)


def grid_from_counts(n_frame: int, n_total: int) -> tuple[int, int] | None:
    """rows <= cols with 2 (rows + cols) - 4 = n_frame and rows * cols = n_total, if any."""
    s = (n_frame + 4) / 2
    disc = s * s - 4 * n_total
    if disc < 0:
        return None
    r = (s - np.sqrt(disc)) / 2
    R, C = int(round(r)), int(round(s - r))
    return (R, C) if R >= 2 and R * C == n_total and 2 * (R + C) - 4 == n_frame else None


def assemble_frame(frame: list[int], corners: set[int], cost: PairCost, cfg: FrameConfig = FrameConfig(),
                   rows: int | None = None, cols: int | None = None, n_total: int | None = None,
                   workers: int = 1) -> Frame:
    """The frame as an asymmetric TSP cycle through the frame pieces (Burdea & Wolfson, II-C).

    Parameters
    ----------
    frame : list of int
        Frame (corner and edge) piece ids.
    corners : set of int
        The four corner pieces.
    cost : PairCost
    cfg : FrameConfig
    rows, cols : int, optional
        The grid, when known: the runs between the corners must then fit it.
    n_total : int, optional
        All pieces, frame and interior, for choosing a grid that fits them.
    workers : int
        Threads for the exact cycles with the corners held, one each way round.

    Returns
    -------
    Frame
        The cycle, starting at a corner beginning a top row, its runs, grid, cost and whether it is exact.

    Raises
    ------
    ValueError
        Fewer than four corners or no frame round them.
    """
    if len(frame) < 4 or len(corners) != 4:
        hint = "" if rows and cols else "; with pieces missing, give the grid (rows and cols)"
        raise ValueError(f"need 4 corner pieces and a frame round them, found {len(corners)} corners "
                         f"among {len(frame)} frame pieces{hint}")
    M = frame_costs(frame, cost)
    tour, exact = None, False
    if len(frame) <= cfg.exact_limit:
        tour = solve_atsp_exact(M, cfg.exact_seconds)
        exact = tour is not None
    if tour is None:
        tour = solve_atsp_heuristic(M, cfg.heuristic_starts)
    cyc = [frame[i] for i in tour]
    runs, pos = corner_runs(cyc, corners)
    want = (rows, cols) if rows and cols else (grid_from_counts(len(frame), n_total) if n_total else None)
    if want is not None and not runs_fit(runs, *want):
        # The cycle puts the corners where no rows x cols frame has them: rebuild it with the
        # corners held at their places, trying both ways round (a top row of cols or of rows).
        best = _cycle_with_corners(M, np.array([p in corners for p in frame]), want, cfg, workers)
        if best is not None:
            tour, exact = best, False
            cyc = [frame[i] for i in tour]
            runs, pos = corner_runs(cyc, corners)
    if rows is None or cols is None:
        if rectangular(runs):
            a, b = runs[0] + 2, runs[1] + 2
        else:
            g = grid_from_counts(len(frame), n_total) if n_total else None
            a, b = (g[1], g[0]) if g else (runs[0] + 2, runs[1] + 2)
        cols, rows = (a, b) if a >= b else (b, a)
    # Start at the corner that begins a run of cols - 2 edge pieces (the top row).
    start = next((k for k in range(4) if runs[k] == cols - 2), 0)
    cyc = cyc[pos[start]:] + cyc[: pos[start]]
    return Frame(tuple(cyc), rows, cols, tour_cost(M, tour), exact, runs)


def _cycle_with_corners(M: np.ndarray, is_corner: np.ndarray, want: tuple[int, int],
                        cfg: FrameConfig, workers: int = 1) -> list[int] | None:
    """The cheapest cycle for the grid ``want`` either way round: exact (:func:`corner_cycle_exact`) when it
    finishes within ``cfg.corner_exact_seconds``, else the cheaper of its best found and
    :func:`_cycle_by_beam`'s.  With ``workers`` over 1 the two ways round are solved side by side in threads
    (HiGHS lets go of the GIL)."""
    found, optimal = [], True
    if len(M) <= cfg.exact_limit:
        shapes = list({(want[0], want[1]), (want[1], want[0])})
        with ThreadPoolExecutor(max_workers=max(1, min(workers, len(shapes)))) as pool:
            for t, done in pool.map(lambda rc: corner_cycle_exact(M, is_corner, rc[0], rc[1], cfg.corner_exact_seconds),
                                    shapes):
                optimal &= done
                found += [t] if t is not None else []
    if not (optimal and found):
        t = _cycle_by_beam(M, is_corner, want, cfg)
        found += [t] if t is not None else []
    return min(found, key=lambda t: tour_cost(M, t)) if found else None


def corner_cycle_exact(M: np.ndarray, is_corner: np.ndarray, rows: int, cols: int,
                       seconds: float = 20.0) -> tuple[list[int] | None, bool]:
    """The cheapest cycle with the corners where a rows x cols frame has them, by integer programming.

    The assignment problem of :func:`cover_by_cycles` with Miller-Tucker-Zemlin positions ``u`` (which
    forbid subtours and number the cycle from a corner at position 0), and each other corner given one of
    the positions cols - 1, cols + rows - 2 and 2 cols + rows - 3: the constraint :func:`frame_beam` keeps
    by search, solved to optimality by SciPy's HiGHS.

    Parameters
    ----------
    M : ndarray (n, n)
        Arc costs; n must be the frame's 2 (rows + cols) - 4 cells.
    is_corner : ndarray of bool (n,)
    rows, cols : int
    seconds : float
        Time budget of HiGHS.

    Returns
    -------
    (list of int or None, bool)
        The cycle from a corner (indices into ``M``) or None, and whether it is proven optimal; (None, True)
        when no such cycle exists (not four corners, or not one piece per frame cell).
    """
    n = len(M)
    corners = np.flatnonzero(is_corner)
    if len(corners) != 4 or n != 2 * (rows + cols) - 4:
        return None, True
    A, lo, hi = _corner_cycle_rows(n, [int(c) for c in corners], (cols - 1, cols + rows - 2, 2 * cols + rows - 3))
    nx = n * n
    cost = np.zeros(A.shape[1])
    cost[:nx] = np.where(np.isfinite(M), np.minimum(M, BIG), BIG).ravel()
    lb, ub = np.zeros(A.shape[1]), np.ones(A.shape[1])
    ub[np.arange(n) * (n + 1)] = 0                      # no self loops
    lb[nx:nx + n], ub[nx:nx + n] = 1, n - 1             # positions
    lb[nx + corners[0]] = ub[nx + corners[0]] = 0       # the first corner starts the cycle
    integrality = np.ones(A.shape[1])
    integrality[nx:nx + n] = 0
    res = milp(cost, constraints=[LinearConstraint(A, lo, hi)], integrality=integrality, bounds=Bounds(lb, ub),
               options={"time_limit": seconds})
    if res.x is None:
        return None, res.status == 2                    # 2: infeasible, so nothing to find
    succ = np.argmax(res.x[:nx].reshape(n, n) > 0.5, axis=1)
    tour = [int(corners[0])]
    while len(tour) < n and succ[tour[-1]] != tour[0]:
        tour.append(int(succ[tour[-1]]))
    return (tour, res.status == 0) if len(tour) == n else (None, False)


def _corner_cycle_rows(n: int, corners: list[int], places: tuple[int, int, int]):
    """The constraint rows of :func:`corner_cycle_exact` over x (n * n arcs), u (n positions) and z (3 x 3:
    other corner k at place q): one successor and one predecessor each; u_i - u_j + n x_ij <= n - 1 for j not
    the first corner; each other corner at one place, each place taken once, u of a corner its place's."""
    nx = n * n
    i, j = np.divmod(np.arange(nx), n)
    off = i != j
    rows = [np.r_[i[off], n + j[off]]]
    cols = [np.r_[np.arange(nx)[off], np.arange(nx)[off]]]
    vals = [np.ones(2 * off.sum())]
    lo, hi = [np.ones(2 * n)], [np.ones(2 * n)]
    mtz = off & (j != corners[0])
    m = int(mtz.sum())
    r0 = 2 * n + np.arange(m)
    rows += [r0, r0, r0]
    cols += [nx + i[mtz], nx + j[mtz], np.flatnonzero(mtz)]
    vals += [np.ones(m), -np.ones(m), np.full(m, float(n))]
    lo.append(np.full(m, -np.inf))
    hi.append(np.full(m, n - 1.0))
    r = 2 * n + m
    z = nx + n + np.arange(9).reshape(3, 3)              # z[k, q]
    for k, c in enumerate(corners[1:]):
        rows += [np.full(3, r), np.full(4, r + 1)]       # one place; u_c = sum_q place_q z_kq
        cols += [z[k], np.r_[nx + c, z[k]]]
        vals += [np.ones(3), np.r_[1.0, -np.asarray(places, float)]]
        lo.append(np.array([1.0, 0.0]))
        hi.append(np.array([1.0, 0.0]))
        r += 2
    for q in range(3):
        rows.append(np.full(3, r + q))
        cols.append(z[:, q])
        vals.append(np.ones(3))
    lo.append(np.ones(3))
    hi.append(np.ones(3))
    A = coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                   shape=(r + 3, nx + n + 9)).tocsr()
    return A, np.concatenate(lo), np.concatenate(hi)


def _cycle_by_beam(M: np.ndarray, is_corner: np.ndarray, want: tuple[int, int],
                   cfg: FrameConfig) -> list[int] | None:
    """The cheapest :func:`frame_beam` cycle for the grid ``want`` either way round; the beam 4 times as wide,
    up to ``cfg.beam_max_kbest``, while that cycle holds a mating that cannot be (a narrow beam among alike
    pieces runs into dead ends a feasible cycle avoids)."""
    kbest = cfg.beam_kbest
    while True:
        best = None
        for R, C in {(want[0], want[1]), (want[1], want[0])}:
            t = frame_beam(M, is_corner, R, C, kbest)
            if t is not None and (best is None or tour_cost(M, t) < tour_cost(M, best)):
                best = t
        if best is None or tour_cost(M, best) < BIG or 4 * kbest > cfg.beam_max_kbest:
            return best
        kbest *= 4


def frame_beam(M: np.ndarray, is_corner: np.ndarray, rows: int, cols: int, kbest: int = 200) -> list[int] | None:
    """Best cycle with the corners where a rows x cols frame has them, by beam search.

    The paper left unused that the four corners split the frame into opposite
    runs of equal length.  When the unconstrained cycle breaks that, this
    search builds the cycle position by position from a corner, corners only at
    positions 0, cols - 1, cols + rows - 2 and 2 cols + rows - 3, keeping the
    ``kbest`` cheapest partial cycles.  With more frame pieces than the frame
    has cells (pieces of another puzzle mixed in), the cheapest cycle leaves the
    extra ones out.  Returns indices into ``M`` (one per frame cell), or None
    when the pieces cannot fill the grid's frame.
    """
    n_pos = 2 * (rows + cols) - 4
    corner_pos = {0, cols - 1, cols + rows - 2, 2 * cols + rows - 3}
    corners = np.flatnonzero(is_corner)
    edges = np.flatnonzero(~is_corner)
    if len(corners) < 4 or len(edges) < n_pos - 4:
        return None
    beam = [(0.0, [int(c)], 1 << int(c)) for c in corners[: 1 if len(corners) == 4 else len(corners)]]
    for k in range(1, n_pos):
        allowed = corners if k in corner_pos else edges
        nxt = []
        for cost, seq, used in beam:
            free = [int(j) for j in allowed if not used >> int(j) & 1]
            if not free:
                continue
            c = M[seq[-1], free]
            for idx in np.argsort(c)[: max(1, min(len(free), 8))]:
                j = free[int(idx)]
                nxt.append((cost + float(c[idx]), seq + [j], used | (1 << j)))
        if not nxt:
            return None
        nxt.sort(key=lambda s: s[0])
        beam = nxt[:kbest]
    best = min(beam, key=lambda s: s[0] + M[s[1][-1], s[1][0]])
    return best[1]
