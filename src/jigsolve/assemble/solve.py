"""Global assembly (Burdea & Wolfson, II-C): from pieces to a placed, posed solution."""

from __future__ import annotations

import contextlib
import itertools
import time
from collections import Counter
from dataclasses import dataclass, field, replace

import numpy as np

from ..config import check_numbers
from ..match import Candidates, MatchConfig, all_pairs
from ..model import Piece, Placement, PuzzleSolution, Solution
from ..parallel import Forked
from .breakpoints import BreakpointRepairConfig, repair_rounds, suspect_limit, suspects
from .clusters import (Cluster, ClusterConfig, cluster_cells, grid_placements, grid_symmetric, grow_clusters,
                       quarter_turned, rotate_cell, split_at_dearest)
from .confidence import best_other, blocking_pair, placed_mates, puzzle_confidence
from .frame import Frame, FrameConfig, assemble_frame, corner_runs, frame_grid, grid_from_counts, rectangular
from .mixed import MixedConfig, PuzzleCountError, assign_interior, cluster_frames, frame_cover
from .greedy import greedy_cells, median_best, rival_normalised, side_cost_matrix, starts
from .interior import (BeamConfig, CappedCost, adjacent_matings, beam_fill, constrained_order, count_big, fill_interior,
                       grid_cost, neighbour_cost, placed_neighbours, repair_by_swaps, total_cost)
from .pose import fit_poses, grid_pitch
from .sides import BIG, BOTTOM, LEFT, RIGHT, TOP, PairCost, facing


@dataclass(frozen=True)
class AssemblyConfig:
    """Global assembly (II-C).

    A user sets ``rows``, ``cols`` (the grid, when pieces are missing) and ``loop_closure``; the nested configs
    and the rest are tuned on the synthetic and real sets (docs/benchmarks.md, "Global assembly").

    Attributes
    ----------
    repair : bool
        Swap interior pieces after the beam while the total cost drops.
    swap_reach : int
        On the whole grid, the swap repair also tries every pair of pieces at most this many steps apart along
        rows and columns, and swaps blocks of pieces near dear matings (0: only the
        pieces next to dear matings): alike shapes can put two pieces in each other's cells with no dear
        mating to show it.
    whole_grid_kbest, whole_grid_limit : int
        Up to ``whole_grid_limit`` pieces, also fill frame and interior together with this KBEST and keep the
        cheaper answer (0: never): similar shapes do not tell the frame alone, and a wrong frame often shows no
        sign, while filled with the interior the loop closure pins it down.
    wider_kbest : int
        When the frame-first interior holds a mating that cannot be, it is filled again keeping this many
        partial solutions, and the cheaper fill is kept (0, or not above the beam's KBEST: never). With a few
        misread pieces the right grid holds such a mating too, and a narrower beam loses it to a scrambled one.
    loop_closure : {'auto', 'on', 'off'}
        The 2 x 2 loop closure and the whole-grid try; 'auto': on when fewer than ``ambiguous_below`` of the
        sides are their best candidate's best (where the scores separate the mates they only cost time).
    doubt : float
        A piece put in the last free cell by elimination whose dearest mating costs over this many median best
        scores makes the solution doubtful there: not complete (exit 1), listed under ``doubtful``. Also where
        the swap repair on the whole grid swaps blocks of pieces (near matings this dear), and what one mating
        counts at most in the gains of its near and block swaps.
    doubt_share : float
        A whole grid is doubtful too when more of its matings than this share (and more than one) cost over
        ``doubt`` median best scores and have a side with a partner that would rather mate it (a blocking
        pair): not complete (exit 1), the matings listed under ``dear_matings``.
    dear_share : float
        ... or more than this share of them (and more than two) cost over ``doubt``, blocked or not.
    mate_elsewhere : float
        ... or when one of them costs over this many times what a side of it could mate elsewhere (its best
        other candidate, listed as ``elsewhere``): that side is placed wrong, not misread by vision.
    frame_free : {'auto', 'on', 'off'}
        Assemble without a frame, as clusters grown from the surest matings (:mod:`.clusters`): 'auto' when
        no frame can be built (fragments, part of a box), 'on' always, 'off' never.
    misread_strip_share : float
        With four corners found, pieces with three flat sides or two opposite ones (a strip's) fewer than this
        share of all are misread outlines, set aside, not a strip: two pieces touching or one on another
        (atsmon-varon-572).
    clusters : ClusterConfig
        When the frame-free assembly joins two clusters.
    seeded : bool
        Also fill the grid around the clusters grown from the surest matings, and keep the cheapest grid: laid
        in where their frame pieces sit in the frame (the interior filled), and laid in by their own flat
        sides where they fit one way only (frame cells filled too). A beam that fills row by row from the
        frame can go wrong early and never recover, and with alike shapes the frame itself can be wrong; the
        clusters hold what the matings are sure of.
    seed_min : int
        A cluster seeds the grid by the frame when at least this many of its frame pieces agree with the frame.
    seed_share : float
        ... and the clusters seed the grid only when they fix at least this share of its interior cells' count
        (with fewer, the fill is the row-by-row beam again, at its cost in time).
    greedy_limit : int
        When the grid so far holds a mating that cannot be, also grow it surest first, one piece at a time
        (:mod:`.greedy`, each mating's cost over its sides' second best ones), for up to this many pieces (0:
        never; two cost matrices of 32 (4 n)^2 bits each are held at once), fill what it leaves, and keep it
        when it holds more mutual best matings: vision misreads a few sides of a large real set, their true
        matings then look impossible, and a grid that avoids them can be scrambled and still the cheaper.
    greedy_starts : int
        ... grown from each of this many first pieces (those with the most mutual best sides), the grid with
        the most mutual best matings kept: a wrong piece early misleads the rest, and the first piece decides
        much of it.
    puzzles : int, optional
        How many puzzles are mixed in the pieces; None: one, unless more than four corners are found, when
        the frames found say (:mod:`.mixed`).
    grids : tuple of (int, int)
        Several puzzles mixed, each puzzle's grid (rows, cols): a frame found is a puzzle's when its grid is
        one of these; a grid no frame has (its frame pieces missing) is filled with the pieces left over.
    mixed : MixedConfig
        Finding the frames of several puzzles.
    """

    match: MatchConfig = field(default_factory=MatchConfig)
    frame: FrameConfig = field(default_factory=FrameConfig)
    beam: BeamConfig = field(default_factory=BeamConfig)
    rows: int | None = None
    cols: int | None = None
    repair: bool = True
    swap_reach: int = 2
    whole_grid_kbest: int = 600
    whole_grid_limit: int = 600
    wider_kbest: int = 800
    loop_closure: str = "auto"
    ambiguous_below: float = 0.95
    breakpoints: BreakpointRepairConfig = field(default_factory=BreakpointRepairConfig)
    doubt: float = 3.0
    doubt_share: float = 0.01
    dear_share: float = 0.05
    mate_elsewhere: float = 4.0
    frame_free: str = "auto"
    misread_strip_share: float = 0.1
    clusters: ClusterConfig = field(default_factory=ClusterConfig)
    seeded: bool = True
    seed_min: int = 2
    seed_share: float = 0.25
    greedy_limit: int = 2000
    greedy_starts: int = 4
    greedy_cap: float = 2.5
    puzzles: int | None = None
    grids: tuple = ()
    mixed: MixedConfig = field(default_factory=MixedConfig)

    def __post_init__(self) -> None:
        for name in ("loop_closure", "frame_free"):
            if getattr(self, name) not in ("auto", "on", "off"):
                raise ValueError(f"{name} must be 'auto', 'on' or 'off', got {getattr(self, name)!r}")
        check_numbers(self, at_least_one=("seed_min", "greedy_starts"), whole=("swap_reach", "greedy_limit"),
                      positive=("ambiguous_below", "doubt", "doubt_share", "dear_share", "seed_share",
                                "mate_elsewhere", "greedy_cap"))
        if any(not (isinstance(g, tuple) and len(g) == 2 and all(isinstance(v, int) and v >= 1 for v in g))
               for g in self.grids):
            raise ValueError(f"AssemblyConfig.grids must be (rows, cols) pairs of whole numbers, got {self.grids!r}")
        for name in ("rows", "cols", "puzzles"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, int) and v >= 1):
                raise ValueError(f"AssemblyConfig.{name} must be a whole number of at least 1, got {v!r}")


def frame_cell_sequence(rows: int, cols: int) -> list[tuple[tuple[int, int], tuple[int, ...]]]:
    """Frame cells walked clockwise from the top-left corner, each with its outward directions."""
    seq: list[tuple[tuple[int, int], tuple[int, ...]]] = []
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


def frame_positions(rows: int, cols: int) -> set[tuple[int, int]]:
    """Every frame cell of a rows x cols grid, filled or not: the swap repair keeps frame and interior pieces
    apart by these, so that a frame cell filled late (by elimination) still counts as one."""
    return {cell for cell, _ in frame_cell_sequence(rows, cols)}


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
                    cand: Candidates, beam: BeamConfig, progress=None, zigzag: bool = True,
                    workers: int = 1) -> tuple[dict, float]:
    """:func:`beam_fill` over the whole grid, scanned row by row and, on the grid turned a quarter, column by
    column; the cheaper wins.  With pieces missing, which cells a row-major scan reaches before their
    neighbours matters (a piece whose only present neighbour comes later is placed blind).  ``zigzag``:
    the first two rows column by column (:func:`grid_order`), else plainly row by row, which is what
    the sets with pieces missing were measured with (zigzag put one of toystory-back-48's 33 wrong).
    ``workers`` over 1: the turned grid is filled in a worker process meanwhile (the same answer)."""
    shapes = whole_grid_shapes(rows, cols)
    args = (frame_ids, interior, flats, cost, cand, beam, zigzag)
    if len(shapes) == 2 and workers > 1:
        with Forked([(oriented_beam, (*shapes[1], *args))]) as turned:
            results = [oriented_beam(*shapes[0], *args, progress=progress), *turned.results(progress)]
    else:
        results = [oriented_beam(R, C, *args, progress=progress) for R, C in shapes]
    return best_turn(rows, cols, results)


def whole_grid_shapes(rows: int, cols: int) -> tuple[tuple[int, int], ...]:
    """The grids :func:`whole_grid_beam` fills: rows x cols and, unless square (the same problem), cols x rows."""
    return ((rows, cols),) if rows == cols else ((rows, cols), (cols, rows))


def oriented_beam(R: int, C: int, frame_ids, interior, flats, cost, cand, beam, zigzag, progress=None):
    """:func:`whole_grid_beam`'s fill of an R x C grid as it stands (a module function: a worker can run it)."""
    order = grid_order(R, C) if zigzag else [(r, k) for r in range(R) for k in range(C)]
    return beam_fill({}, order, grid_allowed(R, C, frame_ids, interior, flats), cost, cand, beam, progress)


def best_turn(rows: int, cols: int, results: list[tuple[dict, float]]) -> tuple[dict, float]:
    """The cheaper of the fills of :func:`whole_grid_shapes` (``results``, in its order; the first on a tie),
    a turned one turned back a quarter into rows x cols."""
    best = None
    for (R, C), (cells, c) in zip(whole_grid_shapes(rows, cols), results):
        if (R, C) != (rows, cols):
            cells = quarter_turned(cells, R)   # the C x R solution back into rows x cols
        if best is None or c < best[1]:
            best = (cells, c)
    return best


def _grid_from_longer_runs(runs: tuple[int, ...], n_pieces: int) -> tuple[int, int] | None:
    """The grid (rows <= cols) when the frame cycle's opposite ``runs`` differ and the longer of each pair give
    a grid of exactly ``n_pieces`` cells: the frame is short of pieces that vision took for interior ones
    (a straight side with a bump, feather-300), and they will fill its gaps by elimination."""
    a, b = max(runs[0], runs[2]) + 2, max(runs[1], runs[3]) + 2
    if rectangular(runs) or a * b != n_pieces:
        return None
    return min(a, b), max(a, b)


def grid_from_count(n_pieces: int, n_frame: int, max_aspect: float = 3.0,
                    max_short: float = 0.15) -> tuple[int, int] | None:
    """The grid (rows <= cols) of exactly ``n_pieces`` cells, at most ``max_aspect`` long, whose frame needs
    the fewest pieces more than the ``n_frame`` found, when it is short of them by at most ``max_short`` of
    its own (vision took a few frame pieces for interior ones); None when there is none.

    Parameters
    ----------
    n_pieces, n_frame : int
        Pieces found in all, and frame (corner and edge) pieces among them.
    max_aspect : float
        Longest grid accepted, columns over rows.
    max_short : float
        Frame pieces that may be missing, as a share of the grid's frame.

    Returns
    -------
    (rows, cols) or None
    """
    grids = [(r, n_pieces // r) for r in range(2, int(np.sqrt(n_pieces)) + 1)
             if n_pieces % r == 0 and n_pieces // r <= max_aspect * r]
    fits = [(2 * (r + c) - 4 - n_frame, r, c) for r, c in grids if 0 <= 2 * (r + c) - 4 - n_frame
            <= max_short * (2 * (r + c) - 4)]
    return min(fits)[1:] if fits else None


def _grid_near_count(st: "AssemblyState", frame: Frame, n: int) -> bool:
    """The grid from the piece count when the frame's corners make one far from it (a corner piece that is
    no corner, frame pieces taken for interior ones: animals-513), frame and interior then filled together
    with every frame piece, those the frame cycle set aside too; False when no grid of the count fits."""
    frame_ids = [p for p, f in st.flats.items() if f and not _strip_piece(f)]   # a misread strip piece stays out
    guess = grid_from_count(n, len(frame_ids))
    if guess is None:
        return False
    st.rows, st.cols = guess
    frame_set = set(frame_ids)
    back = [u["piece"] for u in st.unplaced if u["piece"] in frame_set]
    st.frame_ids, st.frame = frame_ids, None
    st.unplaced = [u for u in st.unplaced if u["piece"] not in frame_set]
    st.messages.append(f"the frame's corners make a {frame.rows} x {frame.cols} grid, {frame.rows * frame.cols} "
                       f"cells for {n} pieces; {st.rows} x {st.cols} = {n} is the grid of the pieces' count "
                       f"whose frame fits the {len(frame_ids)} frame pieces found: frame and interior are "
                       "filled together in it" + (f", pieces {', '.join(map(str, back))} set aside from the frame "
                                                  "included" if back else ""))
    _set_gaps(st, gaps=True)
    return True


def _frame_cycle(frame_ids: list[int], corners: set[int], cost: PairCost, cfg: "AssemblyConfig", n_pieces: int,
                 unplaced: list[dict], messages: list[str], first: Frame | None = None, workers: int = 1) -> Frame:
    """The frame cycle (ATSP); a doubtful edge piece set aside (into ``unplaced``) while its runs cannot fit.
    ``first``: the cycle of all of ``frame_ids`` already solved (the same call), not solved again."""
    frame = first if first is not None else assemble_frame(frame_ids, corners, cost, cfg.frame, cfg.rows, cfg.cols,
                                                           n_total=n_pieces, workers=workers)
    # Opposite runs of unequal length mean a piece taken for an edge piece that is none (its
    # breakpoints are off): set aside the worst-fitting edge piece of a longer run and solve again.
    for _ in range(3):
        runs = frame.runs
        counts_fit = grid_from_counts(len(frame_ids), n_pieces - len(unplaced)) is not None
        if cfg.rows or counts_fit or rectangular(runs):
            break  # a frame whose size fits the piece count is kept whole
        doubt = _doubtful_frame_piece(frame, corners, cost)
        if doubt is None:
            break
        frame_ids.remove(doubt)
        unplaced.append({"piece": doubt, "reason": "taken for an edge piece but the frame's opposite runs "
                         "differ without it; its breakpoints may be wrong"})
        messages.append(f"piece {doubt} set aside from the frame (opposite frame runs {list(runs)} differ)")
        frame = assemble_frame(frame_ids, corners, cost, cfg.frame, cfg.rows, cfg.cols,
                               n_total=n_pieces - len(unplaced), workers=workers)
    return frame


@dataclass(eq=False)
class Assembly:
    """What :func:`assemble` returns: the solution, the frame cycle, whether it is complete, the messages, the
    timings and the cells."""

    solution: Solution
    frame: Frame | None
    complete: bool
    messages: list[str]
    timings: dict[str, float]
    cells: dict | None = None  # (row, col) -> (piece, orientation)
    grids: list | None = None  # several puzzles: each one's cells, in the solution's order


@dataclass(eq=False)
class AssemblyState:
    """What the stages of :func:`assemble` hand on to each other, in the order they fill it in."""

    pieces: list[Piece]
    cfg: "AssemblyConfig"
    rejected: tuple
    stats: dict | None
    messages: list[str] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)
    unplaced: list[dict] = field(default_factory=list)
    repaired: list[dict] = field(default_factory=list)
    cand: Candidates | None = None
    cost: PairCost | None = None
    flats: dict = field(default_factory=dict)        # piece -> its flat sides
    corners: set = field(default_factory=set)
    frame_ids: list[int] = field(default_factory=list)
    interior: list[int] = field(default_factory=list)
    rows: int | None = None
    cols: int | None = None
    first: Frame | None = None   # the frame cycle, when it was needed before the frame stage
    frame: Frame | None = None
    gaps: bool = False           # pieces missing from the frame: frame and interior filled together
    loops: bool = False          # the loop closure on
    beam_cfg: BeamConfig | None = None
    cells: dict = field(default_factory=dict)        # (row, col) -> (piece, orientation)
    frame_cells: dict = field(default_factory=dict)
    beam_cost: float = 0.0
    whole_grid: dict | None = None
    wider: dict | None = None
    seeded: dict | None = None     # the fill around the surest clusters: its cost against the beam's, kept or not
    doubtful: list = field(default_factory=list)    # pieces put by elimination that fit poorly
    workers: int = 1             # processes the stages may use


def match_stage(st: AssemblyState, workers: int, matching, dask_address=None) -> None:
    """All pairs of sides scored (II-B 7), on a dask cluster when ``dask_address`` is given; pieces whose sides
    match nothing get their breakpoints repaired."""
    cfg = st.cfg
    if matching is None:
        def rescore(pieces):
            return all_pairs(pieces, cfg.match, workers=workers, dask_address=dask_address)

        cand = rescore(st.pieces)
        _note_many_suspects(st, cand)
        st.pieces, cand, st.repaired = repair_rounds(list(st.pieces), cand, rescore, cfg.match, cfg.breakpoints,
                                                      workers)
        if st.repaired:
            st.messages.append(_repair_message(st.repaired))
        st.cand, st.cost = cand, PairCost(st.pieces, cand)
    else:
        st.cand, st.cost = matching
    st.flats = {p.id: st.cost.flats(p.id) for p in st.pieces}
    st.corners = {p for p, f in st.flats.items() if len(f) == 2}
    st.frame_ids = [p for p, f in st.flats.items() if f]
    st.interior = [p for p, f in st.flats.items() if not f]


def _repair_message(repaired: list[dict], listed: int = 8) -> str:
    """The pieces whose breakpoints moved, each with its sides' best matings before and after; beyond ``listed``
    pieces, the medians and the pieces' numbers only."""
    if len(repaired) <= listed:
        return "breakpoints moved on " + ", ".join(
            f"piece {r['piece']} (its sides' best matings {r['before']:g} -> {r['after']:g} x the median)"
            for r in repaired)
    before, after = (float(np.median([r[k] for r in repaired])) for k in ("before", "after"))
    return (f"breakpoints moved on {len(repaired)} pieces (their sides' best matings {before:.3g} -> {after:.3g} x "
            f"the median, the median piece; solution.json lists each): "
            + ", ".join(str(r["piece"]) for r in sorted(repaired, key=lambda r: r["piece"])))


def _note_many_suspects(st: AssemblyState, cand) -> None:
    """Says so when more pieces have a side that matches nothing than the breakpoint repair takes on."""
    if not st.cfg.breakpoints.enabled:
        return
    found, limit = len(suspects(cand, st.cfg.breakpoints)), suspect_limit(len(st.pieces), st.cfg.breakpoints)
    if found > limit:
        st.messages.append(f"{found} pieces have a side that matches no other side well, more than the {limit} "
                           "whose breakpoints are tried again: left as found (pieces missing, or another puzzle "
                           "mixed in?)")


def grid_stage(st: AssemblyState) -> None:
    """The grid: given, or from a frame whose longer runs make one of exactly the pieces; loop closure or not."""
    cfg, n = st.cfg, len(st.pieces)
    st.rows, st.cols = cfg.rows, cfg.cols
    if not (st.rows and st.cols) and len(st.corners) == 4 and grid_from_counts(len(st.frame_ids), n) is None:
        try:
            st.first = assemble_frame(list(st.frame_ids), st.corners, st.cost, cfg.frame, n_total=n,
                                      workers=st.workers)
        except ValueError:
            st.first = None   # the frame stage says why
        guess = _grid_from_longer_runs(st.first.runs, n) if st.first is not None else None
        if guess is not None:
            st.rows, st.cols = guess
            st.messages.append(f"{len(st.frame_ids)} frame pieces fit no grid of {n} pieces, but the frame's "
                               f"longer runs make {st.rows} x {st.cols} = {n}: frame pieces were taken for "
                               "interior ones, so frame and interior are filled together")
    _set_gaps(st)


def _set_gaps(st: AssemblyState, gaps: bool = False) -> None:
    """Whether the grid's frame lacks pieces or ``gaps`` (frame and interior then filled together), and the loop
    closure."""
    cfg, R, C = st.cfg, st.rows, st.cols
    st.gaps = gaps or bool(R and C and (len(st.corners) < 4 or len(st.frame_ids) < 2 * (R + C) - 4))
    # With pieces missing the mutual-best fraction is low without the shapes being alike: "auto" leaves the
    # loops off there, where they lost present pieces (docs/benchmarks.md).
    mutual = st.cost.mutual_fraction
    st.loops = cfg.loop_closure == "on" or (cfg.loop_closure == "auto" and mutual < cfg.ambiguous_below
                                            and not st.gaps)
    st.beam_cfg = cfg.beam if st.loops else replace(cfg.beam, loop_weight=0.0)


def frame_stage(st: AssemblyState) -> Assembly | None:
    """The frame cycle (II-C, an asymmetric TSP) and the grid its runs give; an Assembly when there is none."""
    if st.gaps:
        return None
    cfg, n = st.cfg, len(st.pieces)
    try:
        st.frame = _frame_cycle(st.frame_ids, st.corners, st.cost, cfg, n, st.unplaced, st.messages, st.first,
                                st.workers)
    except ValueError as e:
        if cfg.frame_free == "auto" and not (cfg.rows and cfg.cols):
            return frame_free_stage(st, str(e).split(';')[0])
        st.messages.append(f"no frame: {e}")
        sol = Solution((), tuple(st.pieces), tuple({"piece": p.id, "reason": f"no frame: {e}"} for p in st.pieces),
                       tuple(st.rejected), {**(st.stats or {}), "assembly": {"timings": st.timings}})
        return Assembly(sol, None, False, st.messages, st.timings)
    st.rows, st.cols = R, C = st.frame.rows, st.frame.cols
    if cfg.rows and cfg.cols:
        return None
    # The runs between the corners set the grid; far from the piece count, some corner is no corner
    # (animals-513: a 13 x 13 grid for 513 pieces); with opposite runs unequal, the cycle is wrong somewhere.
    far = not 0.8 <= R * C / n <= 1.25
    if not far and rectangular(st.frame.runs):
        return None
    if not _grid_near_count(st, st.frame, n) and far:
        st.messages.append(f"the frame's corners make a {R} x {C} grid, {R * C} cells for {n} pieces: "
                           "some corner pieces are probably wrong; give the grid with rows and cols")
    return None


def fill_stage(st: AssemblyState, progress) -> None:
    """The interior by the beam search keeping KBEST partial solutions (II-C), or the whole grid with gaps."""
    R, C = st.rows, st.cols
    seq = frame_cell_sequence(R, C)
    if (R - 2) * (C - 2) != len(st.interior):
        st.messages.append(f"{len(st.interior)} interior pieces for {(R - 2) * (C - 2)} interior cells of {R} x {C}")
    if st.gaps:
        # Frame pieces missing: with gaps, the frame's runs could slide along it, so the frame
        # alone cannot be trusted.  Fill the whole grid at once instead, frame pieces (flat sides
        # out) in frame cells, so that the interior pins the frame down as it goes.
        st.messages.append(f"{len(seq) - len(st.frame_ids)} of {len(seq)} frame cells have no piece: "
                           "frame and interior are filled together")
        st.cells, st.beam_cost = whole_grid_beam(R, C, st.frame_ids, st.interior, st.flats, st.cost, st.cand,
                                                 st.beam_cfg, progress, zigzag=False, workers=st.workers)
        st.frame_cells = {cell: st.cells[cell] for cell, _ in seq if cell in st.cells}
    else:
        frame = st.frame
        if len(seq) != len(frame.cycle):
            st.messages.append(f"the frame has {len(frame.cycle)} pieces, a {R} x {C} grid needs {len(seq)}")
        st.frame_cells = {cell: (pid, frame_orientation(st.flats[pid], outward))
                          for (cell, outward), pid in zip(seq, frame.cycle)}
        for pid in frame.cycle[len(seq):]:
            st.unplaced.append({"piece": pid, "reason": "frame piece left over by the frame cycle"})
        in_cycle = set(frame.cycle)
        for pid in st.frame_ids:
            if pid not in in_cycle and all(u["piece"] != pid for u in st.unplaced):
                st.unplaced.append({"piece": pid, "reason": f"frame piece left out: the {R} x {C} frame is cheaper "
                                    "without it (a piece of another puzzle?)"})
        st.cells, st.beam_cost = fill_interior(st.frame_cells, st.interior, R, C, st.cost, st.cand, st.beam_cfg,
                                               progress)
        wider_fill(st, progress)
    st.cells, swaps = repair_by_swaps(st.cells, st.cost, frame_positions(R, C)) if st.cfg.repair else (st.cells, 0)
    if swaps:
        st.messages.append(f"the swap repair moved {swaps} pair{'s' if swaps > 1 else ''} of interior pieces")


def wider_fill(st: AssemblyState, progress) -> None:
    """The frame-first interior filled again with ``cfg.wider_kbest`` partial solutions when it holds a mating
    that cannot be; the cheaper grid kept (with a few misread pieces the right grid holds such matings too, and
    a narrow beam drops it for scrambled ones)."""
    k = st.cfg.wider_kbest
    if k <= st.beam_cfg.kbest or not count_big(st.cells, st.cost):
        return
    cells, beam_cost = fill_interior(st.frame_cells, st.interior, st.rows, st.cols, st.cost, st.cand,
                                     replace(st.beam_cfg, kbest=k), progress)
    before, after = grid_cost(st.cells, st.cost, st.beam_cfg), grid_cost(cells, st.cost, st.beam_cfg)
    st.wider = {"kbest": k, "cost_before": round(before, 6), "cost_after": round(after, 6), "kept": after < before}
    st.messages.append(f"the interior held a mating that cannot be: filled again keeping {k} partial solutions, "
                       f"cost {after:.4f} against {before:.4f}: {'kept' if after < before else 'not kept'}")
    if after < before:
        st.cells, st.beam_cost = cells, beam_cost


def wants_whole_grid(st: AssemblyState) -> bool:
    """Whether :func:`whole_grid_stage` fills the whole grid: ambiguous shapes, no frame gaps, not too many."""
    cfg = st.cfg
    return bool(not st.gaps and st.loops and cfg.whole_grid_kbest and len(st.pieces) <= cfg.whole_grid_limit
                and st.frame_ids and st.interior)


def start_whole_grid(st: AssemblyState) -> Forked:
    """The whole grid's fills (:func:`whole_grid_shapes`) started in child processes, to run beside the
    frame-first fill (:func:`whole_grid_stage` collects them)."""
    args = (st.frame_ids, st.interior, st.flats, st.cost, st.cand,
            replace(st.beam_cfg, kbest=st.cfg.whole_grid_kbest), True)
    return Forked([(oriented_beam, (R, C, *args)) for R, C in whole_grid_shapes(st.rows, st.cols)])


def whole_grid_stage(st: AssemblyState, progress, started: Forked | None = None) -> None:
    """For ambiguous shapes, also fill frame and interior together and keep the cheaper grid; ``started``:
    its fills already under way (:func:`start_whole_grid`)."""
    cfg, R, C = st.cfg, st.rows, st.cols
    if not wants_whole_grid(st):
        return
    if started is not None:
        other, other_cost = best_turn(R, C, started.results(progress))
    else:
        other, other_cost = whole_grid_beam(R, C, st.frame_ids, st.interior, st.flats, st.cost, st.cand,
                                            replace(st.beam_cfg, kbest=cfg.whole_grid_kbest), progress)
    other, _ = repair_by_swaps(other, st.cost, frame_positions(R, C)) if cfg.repair else (other, 0)
    mine, theirs = grid_cost(st.cells, st.cost, st.beam_cfg), grid_cost(other, st.cost, st.beam_cfg)
    st.whole_grid = {"frame_first_cost": round(mine, 6), "whole_grid_cost": round(theirs, 6),
                     # the same answer found both ways (often turned half round) keeps the frame-first one
                     "kept": bool(len(other) >= len(st.cells) and theirs < mine * (1.0 - 1e-6))}
    if not st.whole_grid["kept"]:
        return
    st.messages.append(f"frame and interior filled together (KBEST {cfg.whole_grid_kbest}) cost "
                       f"{theirs:.4f} against {mine:.4f} frame first: kept")
    st.cells, st.beam_cost = other, other_cost
    _frame_from_cells(st)


def _frame_votes(cluster: Cluster, at: dict) -> dict:
    """Per frame piece of the cluster, the (turn, row shift, col shift) that lays it on its cell of the frame."""
    votes = {}
    for pid, (r, c, o) in cluster.where.items():
        if pid in at:
            (gr, gc), go = at[pid]
            turn = (go - o) % 4
            tr, tc = rotate_cell(r, c, turn)
            votes[pid] = (turn, gr - tr, gc - tc)
    return votes


def cluster_in_grid(cluster: Cluster, frame_cells: dict, min_agree: int) -> dict:
    """A cluster's pieces laid into the grid where its frame pieces sit in the frame.

    A cluster joined wrongly somewhere holds parts that the frame lays in differently: each piece is laid in
    as its nearest frame pieces in the cluster (by steps on its grid) lay themselves in, when they all agree
    and at least ``min_agree`` of the cluster's frame pieces agree with them.

    Parameters
    ----------
    cluster : Cluster
    frame_cells : dict
        (row, col) -> (piece, orientation) of the frame.
    min_agree : int

    Returns
    -------
    dict
        (row, col) -> (piece, orientation) of its pieces that are no frame piece.
    """
    at = {pid: (cell, o) for cell, (pid, o) in frame_cells.items()}
    votes = _frame_votes(cluster, at)
    tally: dict = {}
    for v in votes.values():
        tally[v] = tally.get(v, 0) + 1
    out: dict = {}
    if not votes:
        return out
    for pid, (r, c, o) in cluster.where.items():
        if pid in at:
            continue
        steps = {f: abs(r - cluster.where[f][0]) + abs(c - cluster.where[f][1]) for f in votes}
        nearest = min(steps.values())
        near = {votes[f] for f, k in steps.items() if k == nearest}
        if len(near) == 1 and tally[next(iter(near))] >= min_agree:
            turn, dr, dc = next(iter(near))
            tr, tc = rotate_cell(r, c, turn)
            out[(tr + dr, tc + dc)] = (pid, (o + turn) % 4)
    return out


def seeded_cells(st: AssemblyState, grown: list) -> dict:
    """The interior cells the surest clusters (``grown``) fix, laid in where their frame pieces sit in the
    frame: (row, col) -> (piece, orientation)."""
    R, C = st.rows, st.cols
    pool = set(st.interior)
    fixed: dict = {}
    for cl in grown:
        for cell, (pid, o) in cluster_in_grid(cl, st.frame_cells, st.cfg.seed_min).items():
            if 0 < cell[0] < R - 1 and 0 < cell[1] < C - 1 and cell not in fixed and pid in pool:
                fixed[cell] = (pid, o)
    return fixed


def _fits_beside(cells: dict, fixed: dict, cost: PairCost) -> bool:
    """Whether no mating between ``cells`` and the ``fixed`` cells beside them is one that cannot be."""
    return all(neighbour_cost(fixed.get, cost, cell, pid, o) < BIG for cell, (pid, o) in cells.items())


def laid_in_cells(grown: list, rows: int, cols: int, flats: dict, cost: PairCost, splits: int = 8) -> dict:
    """The clusters (``grown``) laid into the grid by their own flat sides, largest first: each that fits one
    way only beside those laid before it (the first, one way up to the grid's own turns), frame cells too.

    Unlike :func:`seeded_cells` this does not trust the frame cycle: with alike shapes the frame found can be
    wrong while the clusters of the surest matings are right. A cluster that fits the grid no way at all (a
    part joined wrongly) is cut in two at its dearest matings (:func:`.clusters.split_at_dearest`), at most
    ``splits`` times in all, and its parts laid in as clusters of their own.
    """
    def layable(cls):   # a cluster without a flat side slides inside the frame: it would fit many ways
        return [c for c in cls if len(c.where) > 1 and any(flats[p] for p in c.where)]
    fixed: dict = {}
    queue = layable(grown)
    while queue:
        cl = queue.pop(0)
        ways = grid_placements(cl, rows, cols, flats)
        if not ways and splits > 0 and len(cl.where) > 2:
            splits -= 1
            queue = sorted(queue + layable(split_at_dearest(cl, cost, flats)), key=lambda c: -len(c.where))
            continue
        ways = [w for w in ways if not fixed.keys() & w.keys() and _fits_beside(w, fixed, cost)]
        if not fixed and ways and all(w in grid_symmetric(ways[0], rows, cols) for w in ways):
            ways = ways[:1]
        if len(ways) == 1:
            fixed.update(ways[0])
    return fixed


def _filled_around(st: AssemblyState, fixed: dict, inside_only: bool, progress, capped: bool = False) -> dict:
    """The grid filled by the beam around ``fixed`` cells (every other cell, or the interior's only), each
    cell when most of its neighbours are decided, then mended by the swap repair (``capped``: judging each
    mating at most ``cfg.doubt`` median best scores, see :func:`repair_cost`)."""
    R, C = st.rows, st.cols
    used = {pid for pid, _ in fixed.values()}
    free = [(r, c) for r in range(R) for c in range(C) if (r, c) not in fixed]
    if inside_only:
        free = [(r, c) for r, c in free if 0 < r < R - 1 and 0 < c < C - 1]
        fixed = {**st.frame_cells, **fixed}
    allowed = grid_allowed(R, C, [p for p in st.frame_ids if p not in used],
                           [p for p in st.interior if p not in used], st.flats)
    other, _ = beam_fill(fixed, constrained_order(set(fixed), free), allowed, st.cost, st.cand,
                         replace(st.beam_cfg, any_side=True), progress)
    cost = repair_cost(st, capped)
    return repair_by_swaps(other, cost, frame_positions(R, C))[0] if st.cfg.repair else other


def repair_cost(st: AssemblyState, capped: bool) -> PairCost:
    """The cost the swap repair judges by: ``st.cost``, or with ``capped`` each mating at most ``cfg.doubt``
    median best scores, as the grid grown surest first was grown: there a mating that cannot be (often a
    true one vision misread) is worth moving no more than a poor one, and uncapped the repair scrambles
    the grid to be rid of it."""
    return CappedCost.of(st.cost, st.cfg.doubt * st.cost.median_best) if capped else st.cost


def _eliminated(cells: dict, st: AssemblyState, whole: bool = False) -> dict:
    """A copy of ``cells`` with its empty interior cells filled by :func:`eliminate` from the interior pieces;
    ``whole``: every empty cell from every piece left, frame pieces in frame cells while it can (a grid grown
    surest first leaves cells that the beam's fill cannot take)."""
    out = dict(cells)
    inner = 0 if whole else 1
    empty = [(r, c) for r in range(inner, st.rows - inner) for c in range(inner, st.cols - inner) if (r, c) not in out]
    placed = {pid for pid, _ in out.values()}
    left = [p.id for p in st.pieces] if whole else st.interior
    frame = (frame_positions(st.rows, st.cols), set(st.frame_ids)) if whole else ()
    for _ in eliminate(out, empty, [p for p in left if p not in placed], st.cost, *frame):
        pass
    return out


def greedy_grid(st: AssemblyState) -> dict:
    """The grid grown surest first (:mod:`.greedy`) from each of ``cfg.greedy_starts`` first pieces, turned onto
    the grid's shape, the one with the most mutual best matings: (row, col) -> (piece, orientation); empty when
    there are more pieces than ``cfg.greedy_limit`` or none grows a grid of that shape."""
    R, C = st.rows, st.cols
    if not 0 < len(st.pieces) <= st.cfg.greedy_limit:
        return {}
    ids = [p.id for p in st.pieces]
    m, flat = side_cost_matrix(ids, st.cost)
    m = rival_normalised(m)
    cap = st.cfg.greedy_cap * median_best(m)
    best: dict = {}
    most = -1
    for first in starts(m, flat, st.cfg.greedy_starts):
        grown = greedy_cells(m, flat, R, C, cap, first)
        cells = {cell: (ids[i], o) for cell, (i, o) in grown.items()}
        if not cells:
            continue
        shape = (max(r for r, _ in cells) + 1, max(c for _, c in cells) + 1)
        cells = cells if shape == (R, C) else quarter_turned(cells, shape[0]) if shape == (C, R) else {}
        n = mutual_matings(cells, st.cost) if cells else -1
        if n > most:
            best, most = cells, n
    return best


def mutual_matings(cells: dict, cost: PairCost) -> int:
    """How many placed matings are mutual best pairs (each side the other's best candidate): Pomeranz et al.'s
    "best buddies" ("A fully automated greedy square jigsaw puzzle solver", CVPR 2011), which estimate how
    much of a grid is right without its truth."""
    return sum(cost.mutual_best(a) == b for a, b, _ in adjacent_matings(cells))


def _by_cost(cells: dict, st: AssemblyState) -> tuple[float, str]:
    """A grid judged by :func:`grid_cost`, its empty interior cells filled by elimination: (value, as read)."""
    value = grid_cost(_eliminated(cells, st), st.cost, st.beam_cfg)
    return value, f"cost {value:.4f}"


def _by_mutual(cells: dict, st: AssemblyState) -> tuple[float, str]:
    """A grid judged by its mutual best matings (more is better, so their count negated): (value, as read)."""
    n = mutual_matings(_eliminated(cells, st), st.cost)
    return -n, f"{n} mutual best matings"


def _seeded_tries(st: AssemblyState, grown: list) -> list[tuple]:
    """The grids :func:`seeded_stage` fills around: (key, fixed cells, the interior only, what, how a grid is
    judged: less is better, and how that reads, and the name of that measure in ``stats``)."""
    R, C = st.rows, st.cols
    tries = [("fixed", {} if st.gaps else seeded_cells(st, grown), True,
              "the interior filled around {n} pieces of the surest clusters", _by_cost, "cost"),
             ("laid_in", laid_in_cells(grown, R, C, st.flats, st.cost), False,
              "the grid filled around {n} pieces of the surest clusters, laid in by their flat sides,", _by_cost,
              "cost")]
    if st.cfg.greedy_limit and count_big(_eliminated(st.cells, st), st.cost):
        tries.append(("greedy", greedy_grid(st), False, "the grid grown surest first ({n} pieces) and filled has",
                      _by_mutual, "mutual"))
    return tries


def seeded_stage(st: AssemblyState, progress) -> None:
    """Fill the grid around the surest clusters too, and keep the cheapest grid: the clusters laid in where their
    frame pieces sit in the frame (:func:`seeded_cells`, the interior filled) and by their own flat sides
    (:func:`laid_in_cells`, the frame's cells filled too). With frame pieces missing the frame lays nothing in;
    the clusters still lay themselves in when no piece is missing (frame pieces read as interior ones).

    When the grid holds a mating that cannot be, also around the grid grown surest first (:func:`greedy_grid`),
    kept when it holds more mutual best matings (:func:`mutual_matings`): a grid that avoids the matings that
    cannot be can be scrambled and still the cheaper, as vision misreads a few sides of a large real set and
    their true matings then look impossible."""
    R, C = st.rows, st.cols
    if not (st.cfg.seeded and st.frame_cells and st.interior) or (st.gaps and len(st.pieces) < R * C):
        return
    grown = grow_clusters([p.id for p in st.pieces], st.cost, st.cand, st.cfg.clusters)
    least = max(1.0, st.cfg.seed_share * (R - 2) * (C - 2))
    judged = {"cost": _by_cost(st.cells, st)}   # the grid so far by each measure, judged once
    st.seeded = {"beam_cost": round(judged["cost"][0], 6), "kept": False}
    for key, fixed, inside_only, what, judge, measure in _seeded_tries(st, grown):
        st.seeded[f"{key}_cells"] = len(fixed)
        if len(fixed) < least:
            continue
        if measure not in judged:
            judged[measure] = judge(st.cells, st)
        mine, mine_says = judged[measure]
        filled = _filled_around(st, fixed, inside_only, progress, capped=key == "greedy")
        # turned onto itself, the grid agreeing most with the one it may replace: the same answer keeps its up
        other = max(grid_symmetric(_eliminated(filled, st, whole=True) if key == "greedy" else filled, R, C),
                    key=lambda g: sum(st.cells.get(cell) == v for cell, v in g.items()))
        # grids compared with the cells their beams left empty filled by elimination, as they will be
        theirs, theirs_say = judge(other, st)
        st.seeded[f"{key}_{measure}"] = round(abs(theirs), 6)
        if len(other) >= len(st.cells) and theirs < mine - 1e-6 * abs(mine):
            st.messages.append(f"{what.format(n=len(fixed))} {theirs_say} against {mine_says}: kept")
            st.cells, st.seeded["kept"] = other, key
            judged = {measure: (theirs, theirs_say)}
    if st.seeded["kept"] in ("laid_in", "greedy"):
        _frame_from_cells(st)


def _frame_from_cells(st: AssemblyState) -> None:
    """``st.frame_cells`` anew from ``st.cells``, filled frame and all, and the frame pieces it leaves out."""
    st.frame_cells = {cell: st.cells[cell] for cell, _ in frame_cell_sequence(st.rows, st.cols) if cell in st.cells}
    placed_now = {pid for pid, _ in st.cells.values()}
    st.unplaced = [u for u in st.unplaced if u["piece"] not in placed_now]
    for pid in st.frame_ids:
        if pid not in placed_now and all(u["piece"] != pid for u in st.unplaced):
            st.unplaced.append({"piece": pid, "reason": "frame piece left out of the grid"})


def eliminate(cells: dict, empty_cells: list, left: list, cost: PairCost, frame: set | frozenset = frozenset(),
              frame_pieces: set | frozenset = frozenset()):
    """Put the cheapest (cell, piece, turn) of the empty cells and pieces left into ``cells``, and again, while
    both remain; yields each placement as it is made (``empty_cells`` and ``left`` shrink).  While a piece of
    ``frame_pieces`` and a cell of ``frame`` are left, or an interior piece and cell, only such pairs are
    tried: an interior piece in a frame cell faces nothing with the side it turns outward, and looks cheap."""
    while empty_cells and left:
        pairs = [(cell, pid) for cell in empty_cells for pid in left if (cell in frame) == (pid in frame_pieces)]
        _, cell, pid, o = min(((neighbour_cost(cells.get, cost, cell, pid, o), cell, pid, o)
                               for cell, pid in pairs or itertools.product(empty_cells, left) for o in range(4)),
                              key=lambda x: x[0])
        cells[cell] = (pid, o)
        empty_cells.remove(cell)
        left.remove(pid)
        yield cell, pid, o


def elimination_stage(st: AssemblyState) -> None:
    """Empty cells take the pieces left over, cheapest first, frame pieces frame cells and interior pieces
    interior ones while both kinds are left (:func:`eliminate`): a wrongly classed piece still finds its cell.
    The swap repair then runs again on the whole grid, nearby pieces too (``cfg.swap_reach``; a piece put in by
    elimination may belong where another went), and each eliminated piece is checked at its final cell as the
    beam checks a placement."""
    cells = st.cells
    placed_ids = {pid for pid, _ in cells.values()}
    empty_cells = [(r, c) for r in range(st.rows) for c in range(st.cols) if (r, c) not in cells]
    left = [pid for pid in st.interior if pid not in placed_ids] + [u["piece"] for u in st.unplaced]
    frame = frame_positions(st.rows, st.cols)
    eliminated = [pid for _, pid, _ in eliminate(cells, empty_cells, left, st.cost, frame, set(st.frame_ids))]
    if st.cfg.repair and (eliminated or st.cfg.swap_reach):
        st.cells, swaps = repair_by_swaps(cells, repair_cost(st, bool(st.seeded and st.seeded["kept"] == "greedy")),
                                          frame, reach=st.cfg.swap_reach, doubt=st.cfg.doubt)
        cells = st.cells
        if swaps:
            st.messages.append(f"on the whole grid, the swap repair made {swaps} move{'s' if swaps > 1 else ''} "
                               "(pieces or blocks swapped)")
    at = {pid: cell for cell, (pid, _) in cells.items()}
    for pid in eliminated:
        _check_eliminated(st, pid, at[pid])
    st.unplaced = [u for u in st.unplaced if u["piece"] in left]
    placed_ids = {pid for pid, _ in cells.values()}
    for pid in st.interior:
        if pid not in placed_ids:
            st.unplaced.append({"piece": pid, "reason": "interior piece left over: no free cell"})
    listed = {u["piece"] for u in st.unplaced}
    for pid in st.frame_ids:   # with frame and interior filled together, the beam may leave one out
        if pid not in placed_ids and pid not in listed:
            st.unplaced.append({"piece": pid, "reason": "frame piece left out of the grid: no free frame cell "
                                "it fits"})


def _check_eliminated(st: AssemblyState, pid: int, cell: tuple[int, int]) -> None:
    """A piece put in by elimination, checked against every placed neighbour: doubtful when its dearest mating
    costs over ``doubt`` times a typical one."""
    o = st.cells[cell][1]
    dearest = max((st.cost((pid, facing(o, d)), side) for d, side in placed_neighbours(st.cells.get, cell)),
                  default=0.0)
    worst = dearest / st.cost.median_best
    if worst > st.cfg.doubt:
        st.doubtful.append({"piece": pid, "cell": list(cell), "worst_mating": round(worst, 2) if dearest < BIG
                            else "cannot mate"})
        how = f"{worst:.1f} times a typical one" if dearest < BIG else "that cannot be"
        st.messages.append(f"piece {pid} put in the last free cell {cell} by elimination fits its neighbours "
                           f"poorly (a mating {how}): doubtful there")
    else:
        st.messages.append(f"piece {pid} put in the last free cell {cell} by elimination")


def dear_matings(cells: dict, cost: PairCost, doubt: float, cand: Candidates | None = None) -> list[dict]:
    """The placed matings that can mate but cost over ``doubt`` times the median best score, dearest first:
    each side (piece, side) and the ratio; with ``cand``, also ``elsewhere``: the cheaper of the two sides'
    best other candidates, in median best scores (None when neither has one), and ``blocked``: whether a side
    of it and a candidate would rather mate each other (:func:`.confidence.blocking_pair`)."""
    out = []
    mates = placed_mates(cells) if cand is not None else {}
    for a, b, _ in adjacent_matings(cells):
        c = cost(a, b)
        if doubt * cost.median_best < c < BIG:
            d = {"a": list(a), "b": list(b), "ratio": round(c / cost.median_best, 2)}
            if cand is not None:
                other = min(best_other(cand, cost.index, a, b), best_other(cand, cost.index, b, a))
                d["elsewhere"] = round(other / cost.median_best, 3) if np.isfinite(other) else None
                d["blocked"] = blocking_pair(cand, cost, mates, a, b)
            out.append(d)
    return sorted(out, key=lambda d: -d["ratio"])


def believable_matings(dear: list[dict], matings: int, cfg: AssemblyConfig) -> tuple[list[dict], bool]:
    """Whether a grid's dear matings (:func:`dear_matings`, with ``elsewhere`` and ``blocked``) leave it believable.

    A dear mating may be a side vision misread, which matches nothing well, or a seam the picture and the shapes
    leave ambiguous: up to ``cfg.dear_share`` of ``matings`` (two at least) are believable when their sides
    have no partner that would rather mate them (not ``blocked``); one blocked, or ``cfg.doubt_share`` of
    ``matings``, may be misread too.  Not one may cost over ``cfg.mate_elsewhere`` times what a side of it
    could mate elsewhere: that side is placed wrong.

    Returns
    -------
    (list of dict, bool)
        The dear matings that make the grid doubtful (those with a far cheaper mate elsewhere, else the
        blocked ones, else all), none when it is believable; and whether it is.
    """
    misplaced = [d for d in dear if _misplaced(d, cfg)]
    blocked = [d for d in dear if d.get("blocked", True)]
    if misplaced:
        return misplaced, False
    if len(blocked) > max(1, cfg.doubt_share * matings):
        return blocked, False
    return (dear, False) if len(dear) > max(2, cfg.dear_share * matings) else ([], True)


def _misplaced(dear: dict, cfg: AssemblyConfig) -> bool:
    """Whether a dear mating costs over ``cfg.mate_elsewhere`` times what a side of it could mate elsewhere."""
    return dear.get("elsewhere") is not None and dear["ratio"] > cfg.mate_elsewhere * dear["elsewhere"]


def _doubtful_message(dear: list[dict], cfg: AssemblyConfig) -> str:
    """The line naming the dear matings that make a grid doubtful, and why: a far cheaper mate elsewhere, a
    side that another would rather mate, or only how many they are."""
    pairs = ", ".join(f"{d['a'][0]}-{d['b'][0]}" for d in dear[:8]) + (" ..." if len(dear) > 8 else "")
    if all(_misplaced(d, cfg) for d in dear):
        why = f" and over {cfg.mate_elsewhere:g} times a mate a side of each has elsewhere"
    elif all(d.get("blocked") for d in dear):
        why = ", each with a side that a side placed elsewhere would rather mate"
    else:
        why = ""
    return (f"{len(dear)} placed matings cost over {cfg.doubt:g} times a typical one{why} (pieces {pairs}): the "
            "solution is doubtful there")


_WHY_NOT = {"kinds": "tab against tab or blank against blank", "flat": "a flat side inside",
            "verified": "ruled out by the verification",
            "unscored": "sides too unlike in span or depth to be scored, or not among each other's candidates"}


def _impossible_message(cells: dict, cost: PairCost) -> str:
    """The placed matings that cannot mate, counted by why (:meth:`PairCost.why_not`)."""
    why = Counter(cost.why_not(a, b) for a, b, _ in adjacent_matings(cells) if cost(a, b) >= BIG)
    parts = "; ".join(f"{n} {_WHY_NOT[r]}" for r, n in why.most_common())
    return (f"{why.total()} placed matings cannot mate ({parts}): the solution is wrong there, or vision misread "
            "those sides")


def finish_stage(st: AssemblyState) -> Assembly:
    """Poses fitted to the cells, the checks (empty cells, impossible matings) and the solution."""
    R, C, cells, cost, frame = st.rows, st.cols, st.cells, st.cost, st.frame
    t0 = time.perf_counter()
    pitch = grid_pitch(st.pieces)
    transforms = fit_poses(cells, {p.id: p for p in st.pieces}, pitch)
    placements = tuple(Placement(pid, r, c, transforms[pid]) for (r, c), (pid, o) in sorted(cells.items()))
    st.timings["pose"] = time.perf_counter() - t0
    empty = R * C - len(cells)
    if empty:
        st.messages.append(f"{empty} of {R * C} cells left empty")
    impossible = count_big(cells, cost)
    if impossible:
        st.messages.append(_impossible_message(cells, cost))
    dear = dear_matings(cells, cost, st.cfg.doubt, st.cand)
    flagged, believable = believable_matings(dear, sum(1 for _ in adjacent_matings(cells)), st.cfg)
    if not believable:
        st.messages.append(_doubtful_message(flagged, st.cfg))
    filled = not empty and not impossible and not st.doubtful and believable   # whatever was left over
    complete = filled and not st.unplaced
    cand = st.cand
    info = {"rows": R, "cols": C, "pitch_px": round(pitch, 2), "frame_exact": frame.exact if frame else None,
            "frame_cost": round(frame.cost, 6) if frame else None, "frame_runs": list(frame.runs) if frame else None,
            "interior_cost": round(st.beam_cost, 6),
            "total_cost": round(total_cost(cells, cost), 6), "impossible_matings": impossible,
            "grid_cost": round(grid_cost(cells, cost, st.beam_cfg), 6), "whole_grid": st.whole_grid, "wider": st.wider,
            "seeded": st.seeded, "grid_complete": filled,
            "mutual_best_fraction": round(cost.mutual_fraction, 4), "loop_closure": st.loops, "picture": cand.picture,
            "breakpoints_repaired": st.repaired, "doubtful": st.doubtful, "dear_matings": dear,
            "pairs_total": cand.pairs_total, "pairs_scored": cand.pairs_scored,
            "either_kind_sides": int(cand.table.either.sum()),
            "confidence": [puzzle_confidence(cells, cost, cand, st.cfg.doubt)],
            "timings": {k: round(v, 3) for k, v in st.timings.items()}}
    sol = Solution((PuzzleSolution(R, C, placements),), tuple(st.pieces), tuple(st.unplaced), tuple(st.rejected),
                   {**(st.stats or {}), "assembly": info})
    return Assembly(sol, frame, complete, st.messages, st.timings, cells)


def _strip_piece(flats: list[int]) -> bool:
    """Three flat sides (a strip's end) or two opposite ones (its middle): a piece no frame cycle can take."""
    return len(flats) == 3 or (len(flats) == 2 and (flats[1] - flats[0]) % 2 == 0)


def _misread_strip(st: AssemblyState, strip: list[int]) -> bool:
    """Whether the strip pieces are misread ones: four corners make a grid's frame, and a strip of them would
    be under ``misread_strip_share`` of the pieces (a 1 x N strip is all strip pieces and has no two-sided
    corner)."""
    return len(st.corners - set(strip)) == 4 and len(strip) < st.cfg.misread_strip_share * len(st.pieces)


def _set_aside(st: AssemblyState, ids: list[int], reason: str) -> None:
    """Pieces kept out of the frame and the interior, unplaced with ``reason``; the last free cells may still
    take them (:func:`elimination_stage`)."""
    st.corners = st.corners - set(ids)
    st.frame_ids = [p for p in st.frame_ids if p not in ids]
    st.interior = [p for p in st.interior if p not in ids]
    st.unplaced.extend({"piece": p, "reason": reason} for p in ids)
    st.messages.append(f"piece{'s' if len(ids) > 1 else ''} {', '.join(map(str, ids))}: {reason}; set aside")


def _upright(cluster, by_id: dict, pitch: float) -> dict:
    """The cluster's cells in the quarter turn that leaves its pieces closest to the turn they lie in on their
    scans (a fragment laid out as assembled comes out as laid out; a cut with no frame has no up)."""
    def tilt(turn: int) -> float:
        cells = cluster_cells(cluster, turn)
        poses = fit_poses(cells, by_id, pitch, iterations=1)
        return float(sum(1.0 - np.cos(np.arctan2(T[1, 0], T[0, 0])) for T in poses.values()))
    return cluster_cells(cluster, min(range(4), key=tilt))


def _cluster_puzzles(grown: list, by_id: dict, pitch: float, cost: PairCost) -> tuple[list, list, int]:
    """Clusters of two pieces or more as puzzles of their own: (puzzles, their cells, impossible matings)."""
    puzzles, grids, impossible = [], [], 0
    for cl in (c for c in grown if len(c.where) > 1):
        cells = _upright(cl, by_id, pitch)
        transforms = fit_poses(cells, by_id, pitch)
        R, C = 1 + max(r for r, _ in cells), 1 + max(c for _, c in cells)
        puzzles.append(PuzzleSolution(R, C, tuple(Placement(pid, r, c, transforms[pid])
                                                  for (r, c), (pid, o) in sorted(cells.items()))))
        grids.append(cells)
        impossible += count_big(cells, cost)
    return puzzles, grids, impossible


def frame_free_stage(st: AssemblyState, why: str) -> Assembly:
    """Clusters grown from the surest matings (:func:`.clusters.grow_clusters`), each a puzzle of its own with
    its grid from (0, 0); pieces that no mating joined are unplaced.  ``why``: the message's reason."""
    t0 = time.perf_counter()
    strip = all(_strip_piece(f) for f in st.flats.values())
    grown = grow_clusters([p.id for p in st.pieces], st.cost, st.cand, st.cfg.clusters, strip=strip, reseat=True)
    st.timings["clusters"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    pitch = grid_pitch(st.pieces)
    puzzles, grids, impossible = _cluster_puzzles(grown, {p.id: p for p in st.pieces}, pitch, st.cost)
    st.timings["pose"] = time.perf_counter() - t0
    alone = [c for c in grown if len(c.where) == 1]
    st.unplaced += [{"piece": next(iter(c.where)), "reason": "frame-free assembly: no sure mating with any "
                     "other piece"} for c in alone]
    sizes = [len(pz.placements) for pz in puzzles]
    none = f", {len(alone)} pieces in none" if alone else ""
    st.messages.append(f"assembled without a frame ({why}): {len(puzzles)} cluster{'s' * (len(puzzles) != 1)} of "
                       f"{', '.join(map(str, sizes)) or 0} pieces{none}")
    empty = sum(pz.rows * pz.cols - len(pz.placements) for pz in puzzles)
    complete = len(puzzles) == 1 and not st.unplaced and not empty and not impossible
    info = {"rows": puzzles[0].rows if puzzles else 0, "cols": puzzles[0].cols if puzzles else 0,
            "pitch_px": round(pitch, 2), "frame_free": {"clusters": sizes, "empty_cells": empty, "why": why},
            "impossible_matings": impossible, "mutual_best_fraction": round(st.cost.mutual_fraction, 4),
            "picture": st.cand.picture, "breakpoints_repaired": st.repaired, "pairs_total": st.cand.pairs_total,
            "pairs_scored": st.cand.pairs_scored,
            "confidence": [puzzle_confidence(g, st.cost, st.cand, st.cfg.doubt) for g in grids],
            "timings": {k: round(v, 3) for k, v in st.timings.items()}}
    sol = Solution(tuple(puzzles), tuple(st.pieces), tuple(st.unplaced), tuple(st.rejected),
                   {**(st.stats or {}), "assembly": info})
    return Assembly(sol, None, complete, st.messages, st.timings, grids[0] if grids else None)


def leftover_stage(st: AssemblyState, asm: Assembly) -> Assembly:
    """Pieces the grid left over, assembled without a frame into clusters that follow the grid as puzzles of
    their own (pieces of another puzzle, or of this one that the frame could not take)."""
    left = [u["piece"] for u in asm.solution.unplaced]
    if st.cfg.frame_free != "auto" or len(left) < 2:
        return asm
    grown = grow_clusters(left, st.cost, st.cand, st.cfg.clusters)
    puzzles, grids, impossible = _cluster_puzzles(grown, {p.id: p for p in st.pieces}, grid_pitch(st.pieces),
                                                  st.cost)
    if not puzzles:
        return asm
    placed = {pl.piece for pz in puzzles for pl in pz.placements}
    sizes = [len(pz.placements) for pz in puzzles]
    first = len(asm.solution.puzzles)
    info = {**asm.solution.stats["assembly"], "leftover_clusters": sizes, "leftover_impossible": impossible}
    info["confidence"] = info["confidence"] + [puzzle_confidence(g, st.cost, st.cand, st.cfg.doubt) for g in grids]
    sol = replace(asm.solution, puzzles=asm.solution.puzzles + tuple(puzzles),
                  unplaced=tuple(u for u in asm.solution.unplaced if u["piece"] not in placed),
                  stats={**asm.solution.stats, "assembly": info})
    msg = (f"{len(placed)} of the {len(left)} pieces left over by the grid assembled without a frame into "
           f"{len(puzzles)} clusters of {', '.join(map(str, sizes))} pieces, puzzles {first + 1} to "
           f"{first + len(puzzles)} in solution.json")
    return replace(asm, solution=sol, messages=[*asm.messages, msg])


def puzzle_state(st: AssemblyState, ids: list[int], rows: int, cols: int) -> AssemblyState:
    """The state of one of several mixed puzzles: its pieces (frame pieces in cycle order first), matched
    already, in a rows x cols grid."""
    by_id = {p.id: p for p in st.pieces}
    sub = AssemblyState([by_id[i] for i in ids], replace(st.cfg, rows=rows, cols=cols, puzzles=1, grids=()), (),
                        None, cand=st.cand, cost=st.cost, repaired=st.repaired)
    sub.flats = {i: st.flats[i] for i in ids}
    sub.corners = st.corners & set(ids)
    sub.frame_ids = [i for i in ids if st.flats[i]]
    sub.interior = sorted(i for i in ids if not st.flats[i])
    return sub


def _without(asm: Assembly, taken: set) -> Assembly:
    """The assembly without the unplaced pieces another puzzle took."""
    sol = replace(asm.solution, unplaced=tuple(u for u in asm.solution.unplaced if u["piece"] not in taken))
    return replace(asm, solution=sol)


def _grid_complete(asm: Assembly) -> bool:
    """Every cell of the assembly's grid filled and believable (:func:`finish_stage`), whatever pieces it left
    over (a mixed puzzle's leftovers may be another puzzle's)."""
    return bool(asm.solution.puzzles and asm.solution.stats.get("assembly", {}).get("grid_complete"))


def _mixed_solution(st: AssemblyState, asms: list[Assembly], unplaced: list[dict], frames: list) -> Solution:
    """The puzzles solved one by one as one solution: each puzzle's statistics under ``puzzles``."""
    infos = [a.solution.stats.get("assembly", {}) for a in asms]
    for sub in infos:
        for k, v in sub.pop("timings", {}).items():
            st.timings[k] = st.timings.get(k, 0.0) + v
    per = [{k: v for k, v in i.items() if k not in ("confidence", "breakpoints_repaired")}
           | {"complete": _grid_complete(a)} for i, a in zip(infos, asms)]
    info = {**per[0], "puzzles": per, "mixed": {"frames": [len(f) for f in frames], "left_out": len(unplaced)},
            "confidence": [c for i in infos for c in i.get("confidence", [])], "breakpoints_repaired": st.repaired,
            "timings": {k: round(v, 3) for k, v in st.timings.items()}}
    puzzles = tuple(pz for a in asms for pz in a.solution.puzzles[:1])
    return Solution(puzzles, tuple(st.pieces), tuple(unplaced), tuple(st.rejected),
                    {**(st.stats or {}), "assembly": info})


def _frames_asked(st: AssemblyState) -> tuple[list, list, list]:
    """The frames of the mixed puzzles (:func:`.mixed.frame_cover`, else the clusters'), checked against the
    number or the grids asked for: (frames, frame pieces in none, grids asked for that no frame has)."""
    t0 = time.perf_counter()
    found = frame_cover(st.frame_ids, st.corners, st.cost, st.cfg.mixed)
    if found is None:
        found = cluster_frames([p.id for p in st.pieces], st.frame_ids, st.corners, st.cost, st.cand,
                               st.cfg.clusters, st.cfg.frame)
        st.messages.append(f"the frames of the mixed puzzles were not found in {st.cfg.mixed.seconds:g} s; "
                           f"{len(found[0])} taken from the clusters of the surest matings")
    frames, alone = found
    st.timings["frames"] = time.perf_counter() - t0
    rest = [tuple(sorted(g)) for g in st.cfg.grids]
    if rest:   # a frame is a puzzle's only when its grid is one asked for
        kept = []
        for fr in frames:
            g = frame_grid(fr, st.corners)
            if g in rest:
                rest.remove(g)
                kept.append(fr)
            else:
                alone = alone + fr
        frames = kept
    K = st.cfg.puzzles
    if K is not None and not st.cfg.grids and len(frames) != K:
        raise PuzzleCountError(f"{K} puzzles asked for, but the {len(st.frame_ids)} frame pieces "
                               f"({len(st.corners)} corners) close {len(frames)} frame{'s' * (len(frames) != 1)}: "
                               "leave the number out to solve the frames found")
    return frames, alone, rest


def _solve_framed(st: AssemblyState, frames: list, inner: list, progress) -> tuple[list, list]:
    """Each framed puzzle solved in its grid, a puzzle with empty cells again with the others' leftovers."""
    subs = [puzzle_state(st, fr + inner[k], *frame_grid(fr, st.corners)) for k, fr in enumerate(frames)]
    asms = [grid_solve(sub, progress) for sub in subs]
    spare = [u["piece"] for a in asms for u in a.solution.unplaced if u["piece"] in st.interior]
    for k, a in enumerate(asms):
        pz = a.solution.puzzles[0] if a.solution.puzzles else None
        if spare and pz and len(pz.placements) < pz.rows * pz.cols:
            subs[k] = puzzle_state(st, frames[k] + inner[k] + spare, pz.rows, pz.cols)
            asms[k] = grid_solve(subs[k], progress)
            taken = {pl.piece for pl in asms[k].solution.puzzles[0].placements} if asms[k].solution.puzzles else set()
            spare = [p for p in spare if p not in taken]
            asms = [other if j == k else _without(other, taken) for j, other in enumerate(asms)]
    return subs, asms


def mixed_stage(st: AssemblyState, progress) -> Assembly | None:
    """Several puzzles mixed: their frames found together (:func:`.mixed.frame_cover`), each interior piece
    given to the puzzle of its best mates, each puzzle solved in its own grid; a grid asked for that no frame
    has is filled with the pieces left over.  None for one puzzle: the number asked is one, a grid is given,
    or at most four corners are found and neither a number nor grids are asked."""
    K = st.cfg.puzzles
    if K == 1 or (st.cfg.rows and st.cfg.cols) or (K is None and not st.cfg.grids and len(st.corners) <= 4):
        return None
    frames, alone, rest = _frames_asked(st)
    cells = sum(r * c for r, c in (frame_grid(fr, st.corners) for fr in frames))
    if (not frames and not rest) or (K is None and not st.cfg.grids and cells > len(st.pieces)):
        return None   # frames of more cells than pieces: some corner is none (atsmon-varon-572: one of 5)
    label = assign_interior(st.interior, frames, st.corners, st.cost, st.cand, alone=alone)
    subs, asms = _solve_framed(st, frames, [[p for p, j in label.items() if j == k] for k in range(len(frames))],
                               progress)
    left = list(alone) + [p for p in st.interior if p not in label]
    left = list(dict.fromkeys(left + [u["piece"] for a in asms for u in a.solution.unplaced]))
    missing: list = []
    for R, C in rest:   # a puzzle whose frame is not whole: its grid filled from what is left (gaps allowed)
        if len(left) < 2:
            st.messages.append(f"no pieces are left for the {R} x {C} grid asked for: that puzzle is not in the input")
            missing.append((R, C))
            continue
        subs.append(puzzle_state(st, left, R, C))
        asms.append(grid_solve(subs[-1], progress))
        taken = {pl.piece for pz in asms[-1].solution.puzzles for pl in pz.placements}
        left = [p for p in left if p not in taken]
        asms = [a if j == len(asms) - 1 else _without(a, taken) for j, a in enumerate(asms)]
    for k, sub in enumerate(subs):
        st.messages += [f"puzzle {k + 1}: {m}" for m in sub.messages]
    placed = {pl.piece for a in asms for pz in a.solution.puzzles for pl in pz.placements}
    unplaced = list({u["piece"]: u for a in asms for u in a.solution.unplaced if u["piece"] not in placed}.values())
    listed = {u["piece"] for u in unplaced}
    unplaced += [{"piece": p, "reason": "a frame piece in none of the frames found" if p in alone else
                  "an interior piece that mates no puzzle's pieces"} for p in left if p not in listed]
    sol = _mixed_solution(st, asms, unplaced, frames)
    grids = [a.cells for a in asms if a.solution.puzzles]
    if alone:
        st.messages.append(f"{len(alone)} frame pieces are in none of the {len(frames)} frames found")
    complete = all(map(_grid_complete, asms)) and not unplaced and not missing
    return Assembly(sol, asms[0].frame, complete, st.messages, st.timings, grids[0] if grids else None, grids)


def assemble(pieces: list[Piece], cfg: AssemblyConfig = AssemblyConfig(), workers: int = 1, progress=None,
             rejected: tuple = (), stats: dict | None = None,
             matching: tuple[Candidates, PairCost] | None = None, dask_address=None) -> Assembly:
    """Solve one puzzle from its pieces: match all sides, the frame by ATSP, the interior by beam search, poses.

    Parameters
    ----------
    pieces : list of Piece
    cfg : AssemblyConfig
    workers : int
        Threads matching the sides.
    progress : callable, optional
        ``progress(done, total)`` as the beam fills the cells.
    rejected, stats
        Carried into the solution (the vision stage's).
    matching : (Candidates, PairCost), optional
        From an earlier call, with the verification loop's feedback in the cost, instead of matching again.
    dask_address : str or distributed.Client, optional
        Match the sides on this dask.distributed cluster; the result is the same.

    Returns
    -------
    Assembly
        Pieces that cannot be placed are listed in ``unplaced`` with the reason; ``complete`` is True when
        every cell of the grid is filled and no piece is left over.
    """
    st = AssemblyState(list(pieces), cfg, rejected, stats, workers=workers)
    t0 = time.perf_counter()
    match_stage(st, workers, matching, dask_address)
    st.timings["match"] = time.perf_counter() - t0
    if cfg.frame_free == "on":
        return frame_free_stage(st, "as asked")
    strip = [p for p, f in st.flats.items() if _strip_piece(f)]
    if strip and _misread_strip(st, strip):
        _set_aside(st, strip, "three straight sides or two opposite ones, which no piece of a grid with four "
                   "corners has: its outline misread (two pieces touching or one on another?)")
    elif strip and cfg.frame_free == "auto" and not (cfg.rows and cfg.cols):
        return frame_free_stage(st, f"{len(strip)} pieces with three straight sides or two opposite ones: a strip")
    mixed = mixed_stage(st, progress)
    return leftover_stage(st, mixed if mixed is not None else grid_solve(st, progress))


def grid_solve(st: AssemblyState, progress) -> Assembly:
    """One puzzle in a grid from matched pieces: the grid, the frame, the interior, the poses."""
    t0 = time.perf_counter()
    grid_stage(st)
    failed = frame_stage(st)
    if failed is not None:
        return failed
    st.timings["frame"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    with contextlib.ExitStack() as stack:
        # with workers, the whole grid is filled in them while this process fills the frame-first interior
        started = stack.enter_context(start_whole_grid(st)) if st.workers > 1 and wants_whole_grid(st) else None
        fill_stage(st, progress)
        whole_grid_stage(st, progress, started)
    st.timings["interior"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    seeded_stage(st, progress)
    st.timings["seeded"] = time.perf_counter() - t0
    elimination_stage(st)
    return finish_stage(st)
