"""A solution against the ground truth: neighbour and direct accuracy.

Solution pieces are matched to truth pieces by source image and centroid
(within half a piece, one-to-one).  *Neighbour accuracy* is the fraction of
true right/below adjacencies that the solution reproduces with the same
relation, the best over the four turns of the whole grid (and its mirror
images with ``allow_mirror``); *direct accuracy* is the fraction of pieces in
their true cell under the grid symmetry that maximises it.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import linear_sum_assignment

from .model import Solution

__all__ = ["PuzzleScore", "Score", "match_pieces", "score", "format_score", "map_cell", "FragmentScore",
           "score_fragments", "score_by_cells", "adjacent_pairs", "turned_step", "grid_symmetries"]

# A grid symmetry: (turns of 90 degrees clockwise, mirror left-right first).
Symmetry = tuple[int, bool]


def grid_symmetries(allow_mirror: bool) -> list[Symmetry]:
    """The turns of the whole grid (and, with ``allow_mirror``, their mirror images) a solution may differ by.

    Parameters
    ----------
    allow_mirror : bool
        Also the mirror images (backs).

    Returns
    -------
    list of Symmetry
        (quarter turns clockwise, mirrored first), the identity first.
    """
    return [(k, m) for m in ((False, True) if allow_mirror else (False,)) for k in range(4)]


def map_cell(r: int, c: int, rows: int, cols: int, sym: Symmetry) -> tuple[int, int]:
    """Where cell (r, c) of a rows x cols grid goes when the whole grid is turned/mirrored.

    Parameters
    ----------
    r, c : int
        The cell.
    rows, cols : int
        The grid.
    sym : (int, bool)
        Quarter turns clockwise, and a left-right mirror first.

    Returns
    -------
    (row, col)
    """
    turns, mirror = sym
    if mirror:
        c = cols - 1 - c
    for _ in range(turns % 4):
        r, c, rows, cols = c, rows - 1 - r, cols, rows
    return r, c


@dataclass(frozen=True)
class PuzzleScore:
    """One truth puzzle against its best-matching solution puzzle."""

    truth_puzzle: int
    solution_puzzle: int | None
    adjacencies: int
    correct_adjacencies: int
    pieces: int
    correct_cells: int
    placed: int

    @property
    def neighbour_accuracy(self) -> float:
        return self.correct_adjacencies / self.adjacencies if self.adjacencies else 1.0

    @property
    def direct_accuracy(self) -> float:
        return self.correct_cells / self.pieces if self.pieces else 1.0

    @property
    def perfect(self) -> bool:
        return self.correct_adjacencies == self.adjacencies and self.correct_cells == self.pieces


@dataclass(frozen=True)
class Score:
    """A solution against the truth: per truth puzzle, and neighbour and direct accuracy over all."""

    puzzles: tuple[PuzzleScore, ...]
    matched: int      # solution pieces matched to a truth piece
    extra: int        # solution pieces that match no truth piece

    @property
    def neighbour_accuracy(self) -> float:
        a = sum(p.adjacencies for p in self.puzzles)
        return sum(p.correct_adjacencies for p in self.puzzles) / a if a else 1.0

    @property
    def direct_accuracy(self) -> float:
        n = sum(p.pieces for p in self.puzzles)
        return sum(p.correct_cells for p in self.puzzles) / n if n else 1.0

    @property
    def placed(self) -> int:
        """Pieces placed, over all puzzles."""
        return sum(p.placed for p in self.puzzles)

    @property
    def unplaced(self) -> int:
        """Pieces of the truth that the solution left out, over all puzzles."""
        return sum(p.pieces - p.placed for p in self.puzzles)

    @property
    def perfect(self) -> bool:
        """True when every puzzle is perfect: every piece in its cell with its turn."""
        return all(p.perfect for p in self.puzzles)

    def as_dict(self) -> dict:
        """The score as plain numbers for a benchmark's JSON line.

        Returns
        -------
        dict
            The accuracies, counts and one entry per puzzle.
        """
        return {
            "neighbour_accuracy": round(self.neighbour_accuracy, 6),
            "direct_accuracy": round(self.direct_accuracy, 6),
            "perfect": self.perfect,
            "placed": self.placed,
            "unplaced": self.unplaced,
            "extra": self.extra,
            "puzzles": [
                {
                    "truth_puzzle": p.truth_puzzle,
                    "solution_puzzle": p.solution_puzzle,
                    "neighbour_accuracy": round(p.neighbour_accuracy, 6),
                    "direct_accuracy": round(p.direct_accuracy, 6),
                    "adjacencies": p.adjacencies,
                    "correct_adjacencies": p.correct_adjacencies,
                    "pieces": p.pieces,
                    "correct_cells": p.correct_cells,
                    "placed": p.placed,
                }
                for p in self.puzzles
            ],
        }


def _piece_size(truth: Solution) -> float:
    """Side of a grid cell in source pixels: from the generator's stats, else from the corners."""
    if "piece_px" in truth.stats:
        return float(truth.stats["piece_px"])
    d = [np.linalg.norm(np.diff(p.corners, axis=0, append=p.corners[:1]), axis=1).mean() for p in truth.pieces]
    return float(np.median(d)) if d else 1.0


def _source_key(source: str, base: Path | None) -> str:
    p = Path(source)
    if not p.is_absolute() and base is not None:
        p = base / p
    return os.path.normpath(os.path.abspath(p))


def match_pieces(solution: Solution, truth: Solution, solution_dir: Path | None = None,
                 truth_dir: Path | None = None) -> dict[int, int]:
    """Map solution piece id -> truth piece id, by source image and centroid within half a piece.

    Sources are compared as absolute paths (solution paths resolved against
    ``solution_dir``, truth paths against ``truth_dir``); a source that finds
    no such match falls back to its file name when that is unique in the truth.

    Parameters
    ----------
    solution, truth : Solution
    solution_dir, truth_dir : Path, optional
        What relative sources are resolved against.

    Returns
    -------
    dict
        solution piece id -> truth piece id, one to one.
    """
    half = 0.5 * _piece_size(truth)
    by_key: dict[str, list] = {}
    names: dict[str, set[str]] = {}
    for p in truth.pieces:
        key = _source_key(p.source, truth_dir)
        by_key.setdefault(key, []).append(p)
        names.setdefault(Path(p.source).name, set()).add(key)
    groups: dict[str, list] = {}
    for p in solution.pieces:
        key = _source_key(p.source, solution_dir)
        if key not in by_key:
            cands = names.get(Path(p.source).name, set())
            key = next(iter(cands)) if len(cands) == 1 else None
        if key is not None:
            groups.setdefault(key, []).append(p)
    out: dict[int, int] = {}
    for key, sol_pieces in groups.items():
        tr = by_key[key]
        a = np.array([p.centroid for p in sol_pieces])
        b = np.array([p.centroid for p in tr])
        d = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=-1)
        rows, cols = linear_sum_assignment(d)
        for i, j in zip(rows, cols):
            if d[i, j] <= half:
                out[sol_pieces[i].id] = tr[j].id
    return out


def score(solution: Solution, truth: Solution, allow_mirror: bool = False, solution_dir: Path | None = None,
          truth_dir: Path | None = None) -> Score:
    """Score ``solution`` against ``truth`` (see the module docstring for the measures).

    Parameters
    ----------
    solution, truth : Solution
    allow_mirror : bool
        Also accept the grid mirrored (backs).
    solution_dir, truth_dir : Path, optional
        Folders the two documents' relative sources are resolved against.

    Returns
    -------
    Score
    """
    match = match_pieces(solution, truth, solution_dir, truth_dir)
    # Where each truth piece ended up: (solution puzzle, row, col).
    where: dict[int, tuple[int, int, int]] = {}
    for s, pz in enumerate(solution.puzzles):
        for pl in pz.placements:
            if pl.piece in match:
                where[match[pl.piece]] = (s, pl.row, pl.col)
    syms = grid_symmetries(allow_mirror)
    results = []
    for t, tp in enumerate(truth.puzzles):
        cell_of = {pl.piece: (pl.row, pl.col) for pl in tp.placements}
        at = {v: k for k, v in cell_of.items()}
        pairs = [(at[(r, c)], at[(r + dr, c + dc)])
                 for (r, c) in at for dr, dc in ((0, 1), (1, 0)) if (r + dr, c + dc) in at]
        placed = sum(1 for pid in cell_of if pid in where)
        best = PuzzleScore(t, None, len(pairs), 0, len(cell_of), 0, placed)
        for s in range(len(solution.puzzles)):
            best_adj = best_cells = 0
            for sym in syms:
                def g(pid: int, cell_of=cell_of, tp=tp, sym=sym) -> tuple[int, int]:
                    r, c = cell_of[pid]
                    return map_cell(r, c, tp.rows, tp.cols, sym)
                adj = 0
                for a, b in pairs:
                    wa, wb = where.get(a), where.get(b)
                    if wa and wb and wa[0] == s == wb[0]:
                        ga, gb = g(a), g(b)
                        adj += (wb[1] - wa[1], wb[2] - wa[2]) == (gb[0] - ga[0], gb[1] - ga[1])
                cells = sum(1 for pid in cell_of if where.get(pid, (None,))[0] == s and where[pid][1:] == g(pid))
                best_adj, best_cells = max(best_adj, adj), max(best_cells, cells)
            if (best_adj, best_cells) > (best.correct_adjacencies, best.correct_cells) or best.solution_puzzle is None:
                best = PuzzleScore(t, s, len(pairs), best_adj, len(cell_of), best_cells, placed)
        results.append(best)
    return Score(tuple(results), matched=len(match), extra=len(solution.pieces) - len(match))


@dataclass(frozen=True)
class FragmentScore:
    """Clusters (frame-free assembly) against the truth, adjacency by adjacency.

    Attributes
    ----------
    true_adjacencies : int
        Right/below adjacencies of the truth between two pieces that are both in the solution.
    found : int
        Of those, the ones the solution places side by side as in the truth (in one of its puzzles, under
        that puzzle's best turn of the grid).
    made : int
        Adjacencies in the solution's puzzles.
    wrong : int
        Of those, the ones the truth does not have.
    """

    true_adjacencies: int
    found: int
    made: int
    wrong: int

    @property
    def found_fraction(self) -> float:
        """The true adjacencies found, as a fraction (1 when there are none)."""
        return self.found / self.true_adjacencies if self.true_adjacencies else 1.0

    @property
    def wrong_fraction(self) -> float:
        """The adjacencies made that are wrong, as a fraction (0 when none were made)."""
        return self.wrong / self.made if self.made else 0.0


def adjacent_pairs(cells: dict) -> list[tuple[int, int, tuple[int, int]]]:
    """The pieces side by side in a grid.

    Parameters
    ----------
    cells : dict
        (row, col) -> piece id.

    Returns
    -------
    list of (a, b, step)
        Each piece a with the piece b right of it (step (0, 1)) or below it (step (1, 0)).
    """
    return [(a, cells[(r + dr, c + dc)], (dr, dc)) for (r, c), a in cells.items() for dr, dc in ((0, 1), (1, 0))
            if (r + dr, c + dc) in cells]


def turned_step(step: tuple[int, int], sym: Symmetry) -> tuple[int, int]:
    """A step between two cells once the whole grid is turned or mirrored by ``sym``, as in :func:`map_cell`
    (which moves every cell alike, so the step is the moved cell's offset from the moved origin).

    Parameters
    ----------
    step : (int, int)
        (drow, dcol) from one cell to another.
    sym : Symmetry
        One of :func:`grid_symmetries`.

    Returns
    -------
    (int, int)
        The step in the turned grid.
    """
    (r0, c0), (r1, c1) = map_cell(0, 0, 1, 1, sym), map_cell(step[0], step[1], 1, 1, sym)
    return r1 - r0, c1 - c0


def score_by_cells(solution: Solution, true_cell: dict[int, tuple[int, int, int]],
                   allow_mirror: bool = False) -> FragmentScore:
    """Score clusters adjacency by adjacency against each piece's true cell.

    Parameters
    ----------
    solution : Solution
    true_cell : dict
        Solution piece id -> (truth puzzle, row, col).  Two pieces may share a cell (one piece scanned twice);
        a true adjacency counts once however many copies show it.
    allow_mirror : bool
        Also accept each puzzle's grid mirrored (backs).

    Returns
    -------
    FragmentScore
    """
    present = set(true_cell.values())
    truth = {(x, y) for x in present for y in present
             if x[0] == y[0] and (y[1] - x[1], y[2] - x[2]) in ((0, 1), (1, 0))}
    found: set = set()
    made = right = 0
    for pz in solution.puzzles:
        pairs = [(true_cell.get(a), true_cell.get(b), step)
                 for a, b, step in adjacent_pairs({(pl.row, pl.col): pl.piece for pl in pz.placements})]
        made += len(pairs)
        best: list = []
        for sym in grid_symmetries(allow_mirror):
            good = [tuple(sorted((x, y))) for x, y, step in pairs if x and y and x[0] == y[0]
                    and turned_step((y[1] - x[1], y[2] - x[2]), sym) == step]
            best = max(best, good, key=len)
        right += len(best)
        found |= set(best)
    return FragmentScore(len(truth), len(found & truth), made, made - right)


def score_fragments(solution: Solution, truth: Solution, allow_mirror: bool = False,
                    solution_dir: Path | None = None, truth_dir: Path | None = None) -> FragmentScore:
    """Score clusters of a solution adjacency by adjacency: how many true ones it found, how many it made wrong.

    Parameters
    ----------
    solution, truth : Solution
    allow_mirror : bool
        Also accept each puzzle's grid mirrored (backs).
    solution_dir, truth_dir : Path, optional
        What relative sources are resolved against.

    Returns
    -------
    FragmentScore
        See :func:`score_by_cells`; solution pieces are matched to the truth's by :func:`match_pieces`.
    """
    match = match_pieces(solution, truth, solution_dir, truth_dir)
    at = {pl.piece: (t, pl.row, pl.col) for t, tp in enumerate(truth.puzzles) for pl in tp.placements}
    return score_by_cells(solution, {s: at[t] for s, t in match.items() if t in at}, allow_mirror)


def format_score(sc: Score) -> str:
    """Human-readable report, one line per measure and one per puzzle when there are several.

    Parameters
    ----------
    sc : Score

    Returns
    -------
    str
    """
    lines = [
        f"neighbour accuracy {sc.neighbour_accuracy:.4f}",
        f"direct accuracy    {sc.direct_accuracy:.4f}",
        f"placed {sc.placed}, unplaced {sc.unplaced}, unmatched solution pieces {sc.extra}",
        f"perfect: {'yes' if sc.perfect else 'no'}",
    ]
    if len(sc.puzzles) > 1:
        for p in sc.puzzles:
            lines.append(
                f"  truth puzzle {p.truth_puzzle} vs solution puzzle {p.solution_puzzle}: neighbour "
                f"{p.correct_adjacencies}/{p.adjacencies}, direct {p.correct_cells}/{p.pieces}, placed {p.placed}"
            )
    return "\n".join(lines)
