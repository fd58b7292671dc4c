import os
from dataclasses import replace

import pytest

from jigsolve.model import Placement, PuzzleSolution, Solution
from jigsolve.score import map_cell, score
from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth


@pytest.fixture(scope="module")
def truth():
    return make_synth(SynthConfig(cut=CutConfig(4, 5), scan=ScanConfig(px=100, per_sheet=10), seed=3)).truth


def _with_cells(truth, cells, rows=None, cols=None, puzzle=0):
    """The truth with placements moved to ``cells`` (piece id -> (row, col))."""
    pz = truth.puzzles[puzzle]
    placements = tuple(Placement(pl.piece, *cells[pl.piece], pl.transform) for pl in pz.placements if pl.piece in cells)
    new = PuzzleSolution(rows or pz.rows, cols or pz.cols, placements)
    puzzles = list(truth.puzzles)
    puzzles[puzzle] = new
    return replace(truth, puzzles=tuple(puzzles))


def _cells(truth, puzzle=0):
    return {pl.piece: (pl.row, pl.col) for pl in truth.puzzles[puzzle].placements}


def _degree(cells, pid, rows, cols):
    r, c = cells[pid]
    return sum(0 <= r + dr < rows and 0 <= c + dc < cols for dr, dc in ((0, 1), (1, 0), (0, -1), (-1, 0)))


def test_truth_against_itself_is_perfect(truth):
    sc = score(truth, truth)
    assert sc.neighbour_accuracy == 1.0 and sc.direct_accuracy == 1.0 and sc.perfect
    assert (sc.placed, sc.unplaced, sc.extra) == (20, 0, 0)
    assert sc.puzzles[0].adjacencies == 4 * 4 + 3 * 5


@pytest.mark.parametrize("adjacent", [False, True])
def test_swapping_two_pieces_loses_exactly_their_adjacencies(truth, adjacent):
    cells = _cells(truth)
    at = {v: k for k, v in cells.items()}
    a, b = (at[(1, 1)], at[(1, 2)]) if adjacent else (at[(1, 1)], at[(2, 3)])
    cells[a], cells[b] = cells[b], cells[a]
    sc = score(_with_cells(truth, cells), truth)
    lost = _degree(cells, a, 4, 5) + _degree(cells, b, 4, 5) - (1 if adjacent else 0)
    assert sc.puzzles[0].correct_adjacencies == 31 - lost
    assert sc.neighbour_accuracy == pytest.approx((31 - lost) / 31)
    assert sc.direct_accuracy == pytest.approx(18 / 20)
    assert not sc.perfect


@pytest.mark.parametrize("turns", [1, 2, 3])
def test_a_turned_solution_still_scores_one(truth, turns):
    cells = {pid: map_cell(r, c, 4, 5, (turns, False)) for pid, (r, c) in _cells(truth).items()}
    rows, cols = (5, 4) if turns % 2 else (4, 5)
    sc = score(_with_cells(truth, cells, rows, cols), truth)
    assert sc.neighbour_accuracy == 1.0 and sc.direct_accuracy == 1.0 and sc.perfect


def test_a_mirrored_solution_needs_allow_mirror(truth):
    cells = {pid: map_cell(r, c, 4, 5, (0, True)) for pid, (r, c) in _cells(truth).items()}
    mirrored = _with_cells(truth, cells)
    plain = score(mirrored, truth)
    assert plain.neighbour_accuracy < 0.6 and not plain.perfect  # only the below relations survive
    sc = score(mirrored, truth, allow_mirror=True)
    assert sc.neighbour_accuracy == 1.0 and sc.perfect


def test_map_cell_turns_compose():
    for r in range(3):
        for c in range(4):
            assert map_cell(*map_cell(r, c, 3, 4, (1, False)), 4, 3, (3, False)) == (r, c)
            assert map_cell(r, c, 3, 4, (2, False)) == (2 - r, 3 - c)


def test_pieces_are_matched_by_source_and_centroid_not_id(truth):
    # Renumber every piece and nudge its centroid by a third of a piece: still perfect.
    new_id = {p.id: 100 + p.id for p in truth.pieces}
    pieces = tuple(replace(p, id=new_id[p.id], centroid=(p.centroid[0] + 33, p.centroid[1])) for p in truth.pieces)
    pz = truth.puzzles[0]
    placements = tuple(replace(pl, piece=new_id[pl.piece]) for pl in pz.placements)
    sol = Solution((PuzzleSolution(pz.rows, pz.cols, placements),), pieces)
    assert score(sol, truth).perfect
    # More than half a piece away: no longer the same piece.
    far = tuple(replace(p, centroid=(p.centroid[0] + 60, p.centroid[1])) for p in pieces)
    sc = score(replace(sol, pieces=far), truth)
    assert sc.placed == 0 and sc.unplaced == 20 and sc.extra == 20 and sc.neighbour_accuracy == 0.0


def test_sources_resolve_against_their_folders(truth, tmp_path, monkeypatch):
    # The truth says "scan_001.png" relative to its folder; a solution made from the
    # parent folder says "set/scan_001.png" relative to where it was run.
    pieces = tuple(replace(p, source=os.path.join("set", p.source)) for p in truth.pieces)
    sol = replace(truth, pieces=pieces)
    monkeypatch.chdir(tmp_path)
    assert score(sol, truth, truth_dir=tmp_path / "set").perfect


def test_unplaced_pieces_are_counted(truth):
    cells = _cells(truth)
    at = {v: k for k, v in cells.items()}
    del cells[at[(0, 0)]]  # corner piece left out: it had two adjacencies
    sc = score(_with_cells(truth, cells), truth)
    assert (sc.placed, sc.unplaced) == (19, 1)
    assert sc.puzzles[0].correct_adjacencies == 29


def test_several_puzzles_each_against_its_best_match():
    truth = make_synth(SynthConfig(cut=CutConfig(2, 3), scan=ScanConfig(px=80), puzzles=2, seed=9)).truth
    swapped = replace(truth, puzzles=truth.puzzles[::-1])
    sc = score(swapped, truth)
    assert sc.perfect
    assert [p.solution_puzzle for p in sc.puzzles] == [1, 0]
    # One puzzle lost entirely: half the pieces unplaced, and it is not perfect.
    half = replace(truth, puzzles=truth.puzzles[:1])
    sc = score(half, truth)
    assert sc.placed == 6 and sc.unplaced == 6 and not sc.perfect
    assert sc.neighbour_accuracy == pytest.approx(0.5)


def test_a_shifted_solution_keeps_its_adjacencies_but_is_not_perfect(truth):
    # Every piece one column to the right in a grid one wider: each neighbour is right, hardly a cell.
    moved = {pid: (r, c + 1) for pid, (r, c) in _cells(truth).items()}
    sc = score(_with_cells(truth, moved, cols=6), truth)
    assert sc.neighbour_accuracy == 1.0
    assert sc.direct_accuracy <= 0.05 and not sc.perfect   # a turn of the wider grid may hit one cell
