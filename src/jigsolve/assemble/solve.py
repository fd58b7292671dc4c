"""Global assembly (Burdea & Wolfson, II-C): from pieces to a placed, posed solution."""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

from ..match import Candidates, MatchConfig, all_pairs
from ..model import Piece, Placement, PuzzleSolution, Solution
from .breakpoints import BreakpointRepairConfig, repair_breakpoints
from .frame import Frame, FrameConfig, assemble_frame, corner_runs, grid_from_counts
from .interior import (BeamConfig, beam_fill, count_big, fill_interior, grid_cost, neighbour_cost, repair_by_swaps,
                       total_cost)
from .pose import fit_poses, grid_pitch
from .sides import BOTTOM, LEFT, RIGHT, TOP, PairCost


@dataclass(frozen=True)
class AssemblyConfig:
    match: MatchConfig = field(default_factory=MatchConfig)
    frame: FrameConfig = field(default_factory=FrameConfig)
    beam: BeamConfig = field(default_factory=BeamConfig)
    rows: int | None = None
    cols: int | None = None
    repair: bool = True   # swap interior pieces after the beam while the total cost drops
    # Up to whole_grid_limit pieces, also fill the whole grid at once with this KBEST and keep the cheaper of
    # the two answers; 0: never.  The frame alone is chosen on pair scores, which similar shapes do not
    # separate (--similar 8 x 13: 74-82 % of frame links right), and a wrong frame often shows no sign
    # (no impossible mating, no swap); filled together with the interior, the loop closure pins it down.
    whole_grid_kbest: int = 600
    whole_grid_limit: int = 600   # pieces up to which that second try is made (it costs time)
    # The loop closure (interior.loop_closure) and the whole-grid try: "on", "off", or "auto", on when the
    # pair scores are ambiguous, fewer than ambiguous_below of the sides being their best candidate's best
    # (synthetic default pieces 0.998 at 1000 pieces, horses-104 0.995; --similar 0.31-0.38, toystory-48
    # 0.80, tart-324 0.53).  Where the pair scores separate the mates they cost time and change nothing.
    loop_closure: str = "auto"
    ambiguous_below: float = 0.95
    breakpoints: BreakpointRepairConfig = field(default_factory=BreakpointRepairConfig)

    def __post_init__(self) -> None:
        if self.loop_closure not in ("auto", "on", "off"):
            raise ValueError(f"loop_closure must be 'auto', 'on' or 'off', got {self.loop_closure!r}")


def frame_cell_sequence(rows: int, cols: int) -> list[tuple[tuple[int, int], tuple[int, ...]]]:
    """Frame cells walked clockwise from the top-left corner, each with its outward directions."""
    seq = []
    for c in range(cols):
        seq.append(((0, c), (TOP, LEFT) if c == 0 else (TOP, RIGHT) if c == cols - 1 else (TOP,)))
    for r in range(1, rows):
        seq.append(((r, cols - 1), (RIGHT, BOTTOM) if r == rows - 1 else (RIGHT,)))
    for c in range(cols - 2, -1, -1):
        seq.append(((rows - 1, c), (BOTTOM, LEFT) if c == 0 else (BOTTOM,)))
    for r in range(rows - 2, 0, -1):
        seq.append(((r, 0), (LEFT,)))
    return seq


def _doubtful_frame_piece(frame: Frame, corners: set[int], cost: PairCost) -> int | None:
    """The edge piece in a longer-than-opposite frame run whose two matings in the cycle cost most."""
    from .frame import frame_sides

    cyc = list(frame.cycle)
    runs, pos = corner_runs(cyc, corners)
    n = len(cyc)
    worst, worst_cost = None, -1.0
    for k in range(4):
        if runs[k] <= runs[(k + 2) % 4]:
            continue
        for i in range(pos[k] + 1, pos[k] + 1 + runs[k]):
            p, a, b = cyc[i % n], cyc[(i - 1) % n], cyc[(i + 1) % n]
            c = (cost((a, frame_sides(cost.flats(a))[0]), (p, frame_sides(cost.flats(p))[1]))
                 + cost((p, frame_sides(cost.flats(p))[0]), (b, frame_sides(cost.flats(b))[1])))
            if c > worst_cost:
                worst, worst_cost = p, c
    return worst


def frame_orientation(flats: list[int], outward: tuple[int, ...]) -> int:
    """The orientation that turns the most flat sides outward (side (o + d) % 4 faces direction d)."""
    return max(range(4), key=lambda o: (sum((o + d) % 4 in flats for d in outward),
                                        -sum((o + d) % 4 in flats for d in range(4) if d not in outward)))


def grid_allowed(rows: int, cols: int, frame_pieces, interior: list[int], flats: dict[int, list[int]]):
    """For :func:`beam_fill` over a whole grid: corners in corner cells, edge pieces in edge cells,
    each turned with its flat sides out, interior pieces anywhere inside in any turn."""
    corners = [p for p in frame_pieces if len(flats[p]) == 2]
    edges = [p for p in frame_pieces if len(flats[p]) == 1]
    inside = {p: (0, 1, 2, 3) for p in interior}
    table = {}
    for cell, outward in frame_cell_sequence(rows, cols):
        group = corners if len(outward) == 2 else edges
        table[cell] = {p: (frame_orientation(flats[p], outward),) for p in group}
    return lambda cell: table.get(cell, inside)


def grid_order(rows: int, cols: int) -> list[tuple[int, int]]:
    """The order in which :func:`whole_grid_beam` fills a grid: the first two rows column by column
    ((0, 0), (1, 0), (0, 1), (1, 1), ...), then row by row.  So from the second cell pair on, every cell
    but those of the first column closes a 2 x 2 block, and the loop closure checks the top row at once
    instead of leaving it to pair scores alone."""
    first = [(r, c) for c in range(cols) for r in range(min(2, rows))]
    return first + [(r, c) for r in range(2, rows) for c in range(cols)]


def whole_grid_beam(rows: int, cols: int, frame_ids: list[int], interior: list[int], flats: dict, cost: PairCost,
                    cand: Candidates, beam: BeamConfig, progress=None, zigzag: bool = True) -> tuple[dict, float]:
    """:func:`beam_fill` over the whole grid, scanned row by row and, on the grid turned a quarter, column by
    column; the cheaper wins.  With pieces missing, which cells a row-major scan reaches before their
    neighbours matters (a piece whose only present neighbour comes later is placed blind).  ``zigzag``:
    the first two rows column by column (:func:`grid_order`), else plainly row by row, which is what
    the sets with pieces missing were measured with (zigzag put one of toystory-back-48's 33 wrong)."""
    best = None
    for R, C in ((rows, cols), (cols, rows)):
        order = grid_order(R, C) if zigzag else [(r, k) for r in range(R) for k in range(C)]
        cells, c = beam_fill({}, order, grid_allowed(R, C, frame_ids, interior, flats), cost, cand, beam, progress)
        if (R, C) != (rows, cols):
            # Turn the C x R solution a quarter clockwise back into rows x cols: cell (r, c) goes to
            # (c, R - 1 - r) and each piece's orientation advances by one.
            cells = {(k, R - 1 - r): (pid, (o + 1) % 4) for (r, k), (pid, o) in cells.items()}
        if best is None or c < best[1]:
            best = (cells, c)
        if rows == cols:
            break  # a square grid turned a quarter is the same problem
    return best


def _grid_from_longer_runs(runs: tuple[int, ...], n_pieces: int) -> tuple[int, int] | None:
    """The grid (rows <= cols) when the frame cycle's opposite ``runs`` differ and the longer of each pair give
    a grid of exactly ``n_pieces`` cells: the frame is short of pieces that vision took for interior ones
    (a straight side with a bump, feather-300), and they will fill its gaps by elimination."""
    a, b = max(runs[0], runs[2]) + 2, max(runs[1], runs[3]) + 2
    if (runs[0], runs[1]) == (runs[2], runs[3]) or a * b != n_pieces:
        return None
    return min(a, b), max(a, b)


def _frame_cycle(frame_ids: list[int], corners: set[int], cost: PairCost, cfg: "AssemblyConfig", n_pieces: int,
                 unplaced: list[dict], messages: list[str], first: Frame | None = None) -> Frame:
    """The frame cycle (ATSP); a doubtful edge piece set aside (into ``unplaced``) while its runs cannot fit.
    ``first``: the cycle of all of ``frame_ids`` already solved (the same call), not solved again."""
    frame = first if first is not None else assemble_frame(frame_ids, corners, cost, cfg.frame, cfg.rows, cfg.cols,
                                                           n_total=n_pieces)
    # Opposite runs of unequal length mean a piece taken for an edge piece that is none (its
    # breakpoints are off): set aside the worst-fitting edge piece of a longer run and solve again.
    for _ in range(3):
        runs = frame.runs
        counts_fit = grid_from_counts(len(frame_ids), n_pieces - len(unplaced)) is not None
        if cfg.rows or counts_fit or (runs[0] == runs[2] and runs[1] == runs[3]):
            break  # a frame whose size fits the piece count is kept whole
        doubt = _doubtful_frame_piece(frame, corners, cost)
        if doubt is None:
            break
        frame_ids.remove(doubt)
        unplaced.append({"piece": doubt, "reason": "taken for an edge piece but the frame's opposite runs "
                         "differ without it; its breakpoints may be wrong"})
        messages.append(f"piece {doubt} set aside from the frame (opposite frame runs {list(runs)} differ)")
        frame = assemble_frame(frame_ids, corners, cost, cfg.frame, cfg.rows, cfg.cols,
                               n_total=n_pieces - len(unplaced))
    return frame


@dataclass(eq=False)
class Assembly:
    solution: Solution
    frame: Frame | None
    complete: bool
    messages: list[str]
    timings: dict[str, float]
    cells: dict | None = None  # (row, col) -> (piece, orientation)


def assemble(pieces: list[Piece], cfg: AssemblyConfig = AssemblyConfig(), workers: int = 1, progress=None,
             rejected: tuple = (), stats: dict | None = None,
             matching: tuple[Candidates, PairCost] | None = None) -> Assembly:
    """Solve one puzzle from its pieces: match all sides, the frame by ATSP, the interior by beam search, poses.

    Pieces that cannot be placed are listed in ``unplaced`` with the reason;
    ``complete`` is True when every cell of the grid is filled and no piece
    is left over.  ``matching`` passes the candidates and a cost (with the
    verification loop's feedback in it) from an earlier call instead of
    matching again.
    """
    timings: dict[str, float] = {}
    messages: list[str] = []
    t0 = time.perf_counter()
    repaired: list[dict] = []
    if matching is None:
        cand = all_pairs(pieces, cfg.match, workers=workers)
        pieces, repaired = repair_breakpoints(list(pieces), cand, cfg.match, cfg.breakpoints)
        if repaired:
            cand = all_pairs(pieces, cfg.match, workers=workers)
            messages.append("breakpoints moved on " + ", ".join(
                f"piece {r['piece']} (its sides' best matings {r['before']:g} -> {r['after']:g} x the median)"
                for r in repaired))
        cost = PairCost(pieces, cand)
    else:
        cand, cost = matching
    by_id = {p.id: p for p in pieces}
    timings["match"] = time.perf_counter() - t0
    flats = {p.id: cost.flats(p.id) for p in pieces}
    corners = {p for p, f in flats.items() if len(f) == 2}
    frame_ids = [p for p, f in flats.items() if f]
    interior = [p for p, f in flats.items() if not f]
    unplaced: list[dict] = []
    t0 = time.perf_counter()
    R, C = cfg.rows, cfg.cols
    first = None   # the frame cycle, when it is needed before the frame stage (kept for it)
    if not (R and C) and len(corners) == 4 and grid_from_counts(len(frame_ids), len(pieces)) is None:
        try:
            first = assemble_frame(list(frame_ids), corners, cost, cfg.frame, n_total=len(pieces))
        except ValueError:
            first = None   # the frame stage says why
        guess = _grid_from_longer_runs(first.runs, len(pieces)) if first is not None else None
        if guess is not None:
            R, C = guess
            messages.append(f"{len(frame_ids)} frame pieces fit no grid of {len(pieces)} pieces, but the frame's "
                            f"longer runs make {R} x {C} = {len(pieces)}: frame pieces were taken for interior "
                            "ones, so frame and interior are filled together")
    gaps = bool(R and C and (len(corners) < 4 or len(frame_ids) < 2 * (R + C) - 4))
    # With pieces missing from the frame "auto" leaves the loop closure off: many sides then have no mate,
    # which lowers the mutual-best fraction without the shapes being alike, and measured, the loops lost
    # present pieces there (6 x 8 with 15 missing, seed 2: 9 of 33 in place against 24 without; the real
    # sets with pieces missing came out the same either way).
    mutual = cost.mutual_fraction
    loops = cfg.loop_closure == "on" or (cfg.loop_closure == "auto" and mutual < cfg.ambiguous_below and not gaps)
    beam_cfg = cfg.beam if loops else replace(cfg.beam, loop_weight=0.0)
    frame = None
    if not gaps:
        try:
            frame = _frame_cycle(frame_ids, corners, cost, cfg, len(pieces), unplaced, messages, first)
        except ValueError as e:
            messages.append(f"no frame: {e}")
            sol = Solution((), tuple(pieces), tuple({"piece": p.id, "reason": f"no frame: {e}"} for p in pieces),
                           tuple(rejected), {**(stats or {}), "assembly": {"timings": timings}})
            return Assembly(sol, None, False, messages, timings)
        R, C = frame.rows, frame.cols
        if not (cfg.rows and cfg.cols) and not 0.8 <= R * C / len(pieces) <= 1.25:
            # The runs between the corners set the grid; far from the piece count, some corner is no corner
            # (animals-513: a 13 x 13 grid for 513 pieces).
            messages.append(f"the frame's corners make a {R} x {C} grid, {R * C} cells for {len(pieces)} pieces: "
                            "some corner pieces are probably wrong; give the grid with --rows and --cols")
    timings["frame"] = time.perf_counter() - t0
    seq = frame_cell_sequence(R, C)
    if (R - 2) * (C - 2) != len(interior):
        messages.append(f"{len(interior)} interior pieces for {(R - 2) * (C - 2)} interior cells of {R} x {C}")
    t0 = time.perf_counter()
    if gaps:
        # Frame pieces missing: with gaps, the frame's runs could slide along it, so the frame
        # alone cannot be trusted.  Fill the whole grid at once instead, frame pieces (flat sides
        # out) in frame cells, so that the interior pins the frame down as it goes.
        messages.append(f"{len(seq) - len(frame_ids)} of {len(seq)} frame cells have no piece: "
                        "frame and interior are filled together")
        cells, beam_cost = whole_grid_beam(R, C, frame_ids, interior, flats, cost, cand, beam_cfg, progress,
                                           zigzag=False)
        frame_cells = {cell: cells[cell] for cell, _ in seq if cell in cells}
    else:
        if len(seq) != len(frame.cycle):
            messages.append(f"the frame has {len(frame.cycle)} pieces, a {R} x {C} grid needs {len(seq)}")
        frame_cells = {cell: (pid, frame_orientation(flats[pid], outward))
                       for (cell, outward), pid in zip(seq, frame.cycle)}
        for pid in frame.cycle[len(seq):]:
            unplaced.append({"piece": pid, "reason": "frame piece left over by the frame cycle"})
        in_cycle = set(frame.cycle)
        for pid in frame_ids:
            if pid not in in_cycle and all(u["piece"] != pid for u in unplaced):
                unplaced.append({"piece": pid, "reason": f"frame piece left out: the {R} x {C} frame is cheaper "
                                 "without it (a piece of another puzzle?)"})
        cells, beam_cost = fill_interior(frame_cells, interior, R, C, cost, cand, beam_cfg, progress)
    cells, swaps = repair_by_swaps(cells, cost, set(frame_cells)) if cfg.repair else (cells, 0)
    if swaps:
        messages.append(f"the swap repair moved {swaps} pairs of interior pieces")
    whole_grid = None
    if (not gaps and loops and cfg.whole_grid_kbest and len(pieces) <= cfg.whole_grid_limit and frame_ids
            and interior):
        other, other_cost = whole_grid_beam(R, C, frame_ids, interior, flats, cost, cand,
                                            replace(beam_cfg, kbest=cfg.whole_grid_kbest), progress)
        other, _ = repair_by_swaps(other, cost, {c for c, _ in seq}) if cfg.repair else (other, 0)
        mine, theirs = grid_cost(cells, cost, beam_cfg), grid_cost(other, cost, beam_cfg)
        whole_grid = {"frame_first_cost": round(mine, 6), "whole_grid_cost": round(theirs, 6),
                      # the same answer found both ways (often turned half round) keeps the frame-first one
                      "kept": bool(len(other) >= len(cells) and theirs < mine * (1.0 - 1e-6))}
        if whole_grid["kept"]:
            messages.append(f"frame and interior filled together (KBEST {cfg.whole_grid_kbest}) cost "
                            f"{theirs:.4f} against {mine:.4f} frame first: kept")
            cells, beam_cost = other, other_cost
            frame_cells = {cell: cells[cell] for cell, _ in seq if cell in cells}
            placed_now = {pid for pid, _ in cells.values()}
            unplaced = [u for u in unplaced if u["piece"] not in placed_now]
            for pid in frame_ids:
                if pid not in placed_now and all(u["piece"] != pid for u in unplaced):
                    unplaced.append({"piece": pid, "reason": "frame piece left out of the grid"})
    timings["interior"] = time.perf_counter() - t0
    # Empty cells left by the beam take the pieces left over (those set aside from the frame
    # too), the cheapest first: by elimination a wrongly classed piece still finds its cell.
    placed_ids = {pid for pid, _ in cells.values()}
    empty_cells = [(r, c) for r in range(R) for c in range(C) if (r, c) not in cells]
    left = [pid for pid in interior if pid not in placed_ids] + [u["piece"] for u in unplaced]
    while empty_cells and left:
        best = min(((neighbour_cost(cells.get, cost, cell, pid, o), cell, pid, o)
                    for cell in empty_cells for pid in left for o in range(4)), key=lambda x: x[0])
        _, cell, pid, o = best
        cells[cell] = (pid, o)
        empty_cells.remove(cell)
        left.remove(pid)
        messages.append(f"piece {pid} put in the last free cell {cell} by elimination")
    unplaced = [u for u in unplaced if u["piece"] in left]
    placed_ids = {pid for pid, _ in cells.values()}
    for pid in interior:
        if pid not in placed_ids:
            unplaced.append({"piece": pid, "reason": "interior piece left over: no free cell"})
    t0 = time.perf_counter()
    pitch = grid_pitch(pieces)
    transforms = fit_poses(cells, by_id, pitch)
    placements = tuple(Placement(pid, r, c, transforms[pid]) for (r, c), (pid, o) in sorted(cells.items()))
    timings["pose"] = time.perf_counter() - t0
    empty = R * C - len(cells)
    if empty:
        messages.append(f"{empty} of {R * C} cells left empty")
    impossible = count_big(cells, cost)
    if impossible:
        messages.append(f"{impossible} placed matings cannot mate (tab against tab, blank against blank, or a flat "
                        "side inside): the solution is wrong there")
    complete = not unplaced and not empty and not impossible
    info = {"rows": R, "cols": C, "pitch_px": round(pitch, 2), "frame_exact": frame.exact if frame else None,
            "frame_cost": round(frame.cost, 6) if frame else None, "frame_runs": list(frame.runs) if frame else None,
            "interior_cost": round(beam_cost, 6),
            "total_cost": round(total_cost(cells, cost), 6), "impossible_matings": impossible,
            "grid_cost": round(grid_cost(cells, cost, beam_cfg), 6), "whole_grid": whole_grid,
            "mutual_best_fraction": round(mutual, 4), "loop_closure": loops, "picture": cand.picture,
            "breakpoints_repaired": repaired,
            "pairs_total": cand.pairs_total, "pairs_scored": cand.pairs_scored,
            "either_kind_sides": int(cand.table.either.sum()),
            "timings": {k: round(v, 3) for k, v in timings.items()}}
    sol = Solution((PuzzleSolution(R, C, placements),), tuple(pieces), tuple(unplaced), tuple(rejected),
                   {**(stats or {}), "assembly": info})
    return Assembly(sol, frame, complete, messages, timings, cells)
