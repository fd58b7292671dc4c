"""Frame-free assembly: clusters grown from the surest matings (issue 20)."""

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from jigsolve.assemble import AssemblyConfig, assemble
from jigsolve.assemble.clusters import ClusterConfig, _border, _join_borders, rotate_cell, cluster_cells, Cluster
from jigsolve.assemble.sides import LEFT, TOP
from jigsolve.model import Placement, PuzzleSolution, Solution
from jigsolve.score import score, score_by_cells, score_fragments
from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
from jigsolve.vision import collect_inputs, extract_pieces

FREE = AssemblyConfig(frame_free="on")
NUMBERS = Path(__file__).resolve().parents[1] / "data" / "angrybirds_back_numbers.json"


@pytest.fixture(scope="module")
def puzzle_5x7(tmp_path_factory):
    """A 5 x 7 synthetic puzzle read back by the vision stage: (pieces, truth, folder)."""
    folder = tmp_path_factory.mktemp("p5x7")
    synth = make_synth(SynthConfig(cut=CutConfig(5, 7), scan=ScanConfig(px=150, per_sheet=12), seed=3))
    synth.write(folder)
    pieces = list(extract_pieces(collect_inputs([str(folder)])[0]).solution.pieces)
    return pieces, synth.truth, folder


def test_a_complete_puzzle_comes_out_as_by_the_frame(puzzle_5x7):
    pieces, truth, folder = puzzle_5x7
    framed, free = assemble(pieces), assemble(pieces, FREE)
    assert framed.complete and free.complete
    assert len(free.solution.puzzles) == 1
    assert score(free.solution, truth, truth_dir=folder).perfect
    assert score(framed.solution, truth, truth_dir=folder).perfect
    assert free.solution.stats["assembly"]["frame_free"]["clusters"] == [35]


def test_two_fragments_become_two_clusters_with_no_wrong_adjacency(puzzle_5x7):
    pieces, truth, folder = puzzle_5x7
    from jigsolve.score import match_pieces
    match = match_pieces(Solution((), tuple(pieces)), truth, folder, folder)
    cell = {pl.piece: (pl.row, pl.col) for pl in truth.puzzles[0].placements}
    left = {p for p, t in match.items() if cell[t][1] <= 1}          # columns 0-1
    right = {p for p, t in match.items() if cell[t][1] >= 4}         # columns 4-6: column 2-3 taken away
    asm = assemble([p for p in pieces if p.id in left | right], FREE)
    fs = score_fragments(asm.solution, truth, solution_dir=folder, truth_dir=folder)
    assert sorted(len(pz.placements) for pz in asm.solution.puzzles) == [10, 15]
    assert fs.wrong == 0 and fs.found == fs.true_adjacencies == 13 + 22
    assert not asm.complete


def test_a_piece_that_mates_nothing_is_unplaced_with_its_reason(puzzle_5x7):
    pieces, truth, folder = puzzle_5x7
    from jigsolve.score import match_pieces
    match = match_pieces(Solution((), tuple(pieces)), truth, folder, folder)
    cell = {pl.piece: (pl.row, pl.col) for pl in truth.puzzles[0].placements}
    block = [p for p in pieces if cell[match[p.id]][0] <= 1 and cell[match[p.id]][1] <= 1]
    lone = next(p for p in pieces if cell[match[p.id]] == (4, 6))
    asm = assemble(block + [lone], FREE)
    assert [len(pz.placements) for pz in asm.solution.puzzles] == [4]
    assert [u["piece"] for u in asm.solution.unplaced] == [lone.id]
    assert "no sure mating" in asm.solution.unplaced[0]["reason"]


def test_flat_sides_keep_to_one_border_line():
    flats = {1: [TOP], 2: [TOP], 3: []}
    a = _border([(1, 0, 0, 0)], flats)                  # a flat top at row 0
    assert _join_borders(a, _border([(2, 0, 1, 0)], flats)) is not None   # beside it, flat top too
    assert _join_borders(a, _border([(2, 1, 1, 0)], flats)) is None       # a flat top a row lower
    assert _join_borders(a, _border([(3, -1, 0, 0)], flats)) is None      # a piece beyond the top line
    assert _join_borders(a, _border([(3, 0, 1, 0)], flats)) is None       # an open top on the top line
    turned = _border([(2, 0, 1, 1)], {2: [LEFT]})       # orientation 1: side LEFT (0) faces TOP (3)
    assert turned[TOP][0] == 0


def test_cells_turn_with_the_orientations():
    cl = Cluster({1: (0, 0, 0), 2: (0, 1, 0)}, {(0, 0): 1, (0, 1): 2})
    assert cluster_cells(cl) == {(0, 0): (1, 0), (0, 1): (2, 0)}
    # a quarter turn: the row becomes a column, and every orientation advances by one
    assert cluster_cells(cl, 1) == {(0, 0): (1, 1), (1, 0): (2, 1)}
    assert rotate_cell(*rotate_cell(2, 5, 1), 3) == (2, 5)


def test_score_by_cells_counts_wrong_and_found():
    truth_cell = {1: (0, 0, 0), 2: (0, 0, 1), 3: (0, 1, 0)}
    T = np.eye(2, 3)
    right = Solution((PuzzleSolution(2, 2, (Placement(1, 0, 0, T), Placement(2, 0, 1, T), Placement(3, 1, 0, T))),),
                     ())
    fs = score_by_cells(right, truth_cell)
    assert (fs.true_adjacencies, fs.found, fs.made, fs.wrong) == (2, 2, 2, 0)
    swapped = Solution((PuzzleSolution(2, 2, (Placement(1, 0, 0, T), Placement(3, 0, 1, T), Placement(2, 1, 0, T))),),
                       ())
    fs = score_by_cells(swapped, truth_cell)      # the grid transposed: one of the two right under a quarter turn
    assert (fs.found, fs.wrong) == (1, 1)
    assert score_by_cells(swapped, truth_cell, allow_mirror=True).wrong == 0


def test_configs_check_their_values():
    with pytest.raises(ValueError):
        ClusterConfig(plausible=float("nan"))
    with pytest.raises(ValueError):
        AssemblyConfig(frame_free="sometimes")


def test_blue_9_is_one_3x3_cluster_as_laid_out_on_the_scan(shared_data):
    res = extract_pieces(collect_inputs([str(shared_data / "blue-9-300dpi")])[0])
    asm = assemble(list(res.solution.pieces))
    assert asm.complete and len(asm.solution.puzzles) == 1
    pz = asm.solution.puzzles[0]
    assert (pz.rows, pz.cols) == (3, 3)
    centre = asm.solution.piece_by_id()
    by_x = sorted(pz.placements, key=lambda q: centre[q.piece].centroid[0])
    by_y = sorted(pz.placements, key=lambda q: centre[q.piece].centroid[1])
    assert [q.col for q in by_x] == [0, 0, 0, 1, 1, 1, 2, 2, 2]
    assert [q.row for q in by_y] == [0, 0, 0, 1, 1, 1, 2, 2, 2]
    assert any(m.startswith("assembled without a frame (need 4 corner pieces") for m in asm.messages)


def test_angrybirds_backs_agree_with_their_handwritten_numbers(shared_data):
    from jigsolve.vision import VisionConfig
    res = extract_pieces(collect_inputs([str(shared_data / "angrybirds-back-crops")])[0], VisionConfig(back=True))
    asm = assemble(list(res.solution.pieces))
    table = json.loads(NUMBERS.read_text())
    number = {}
    for p in asm.solution.pieces:
        near = min(table["pieces"], key=lambda e: (e["file"] != Path(p.source).name,
                                                   np.hypot(*np.subtract(e["centroid"], p.centroid))))
        number[p.id] = near["number"]
    assert sorted(number.values()) == [1, 1, 2, 2, 4, 5, 7, 7, 8, 8]
    fs = score_by_cells(asm.solution, {p: (0, (n - 1) // 6, (n - 1) % 6) for p, n in number.items()},
                        allow_mirror=True)
    # 1-2, 1-7, 2-8, 7-8 and 4-5 (3 is missing): all found, none wrong
    assert (fs.true_adjacencies, fs.found, fs.wrong) == (5, 5, 0)


def test_the_frame_path_is_kept_when_the_grid_is_given(puzzle_5x7):
    pieces, _, _ = puzzle_5x7
    four = [p for p in pieces if p.kind != "corner"][:10]
    asm = assemble(four, replace(AssemblyConfig(), rows=5, cols=7))
    assert "frame_free" not in asm.solution.stats["assembly"]


@pytest.mark.parametrize("cols", [2, 6])
def test_a_strip_is_solved_without_a_frame(tmp_path, cols):
    synth = make_synth(SynthConfig(cut=CutConfig(1, cols), scan=ScanConfig(px=150, per_sheet=20), seed=4))
    synth.write(tmp_path)
    pieces = list(extract_pieces(collect_inputs([str(tmp_path)])[0]).solution.pieces)
    assert len(pieces) == cols          # the ends have three straight sides, the middles two opposite ones
    flats = sorted(sum(s.kind == "flat" for s in p.sides) for p in pieces)
    assert flats == [2] * (cols - 2) + [3, 3]
    asm = assemble(pieces)
    assert asm.complete and any("a strip" in m for m in asm.messages)
    assert score(asm.solution, synth.truth, truth_dir=tmp_path).perfect


def _hanging_centre(hole_cost: float):
    """A 3 x 3 block (piece 3r + c at (r, c), all upright, sides 0..3 facing left, bottom, right, top) whose
    centre piece 4 hangs below the bottom middle piece 7 by a cheap wrong mating, its cell empty: the
    cluster, the edges and the cost of ``reseat_leaves`` (a typical mating costs 1)."""
    from jigsolve.assemble.clusters import reseat_leaves

    cheap = {}
    for r in range(3):
        for c in range(3):
            p = 3 * r + c
            if c < 2:
                cheap[((p, 2), (p + 1, 0))] = hole_cost if 4 in (p, p + 1) else 0.5
            if r < 2:
                cheap[((p, 1), (p + 3, 3))] = hole_cost if 4 in (p, p + 3) else 0.5
    cheap[((4, 3), (7, 1))] = 0.5      # the wrong mate: 7's lower side has no piece in the block

    def cost(a, b):
        return cheap.get((a, b), cheap.get((b, a), 10.0))

    where = {p: (p // 3, p % 3, 0) for p in range(9) if p != 4}
    where[4] = (3, 1, 0)
    flats = {p: [] for p in range(9)}
    cluster = Cluster(where, {(r, c): p for p, (r, c, _) in where.items()},
                      _border([(p, *w) for p, w in where.items()], flats))
    edges = sorted((1.0, c, a, b) for (a, b), c in cheap.items())
    moved = reseat_leaves({p: cluster for p in range(9)}, edges, cost, 3.0, flats, 1.5)
    return moved, cluster


def test_a_piece_hanging_by_one_mating_moves_into_the_hole_its_loops_close():
    moved, cluster = _hanging_centre(hole_cost=0.6)
    assert moved == 1 and cluster.where[4] == (1, 1, 0) and cluster.cells[(1, 1)] == 4
    assert (3, 1) not in cluster.cells and len(cluster.cells) == 9


def test_a_hole_whose_matings_are_poor_keeps_the_hanging_piece_where_it_is():
    moved, cluster = _hanging_centre(hole_cost=2.5)     # each plausible (under 3), their mean not (over 1.5)
    assert moved == 0 and cluster.where[4] == (3, 1, 0)
