"""The grid filled around the surest clusters: laying a cluster in by the frame or by its own flat sides, and the
fill order."""

from __future__ import annotations

import pytest

from jigsolve.assemble import AssemblyConfig, assemble
from jigsolve.assemble.clusters import (Cluster, border_directions, grid_placements, grid_symmetric, rotate_cell,
                                       split_at_dearest)
from jigsolve.assemble.interior import constrained_order
from jigsolve.assemble.sides import TOP
from jigsolve.assemble.solve import cluster_in_grid, laid_in_cells
from jigsolve.score import score
from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
from jigsolve.vision import collect_inputs, extract_pieces


def _frame(rows, cols):
    cells = [(r, c) for r in range(rows) for c in range(cols) if r in (0, rows - 1) or c in (0, cols - 1)]
    return {cell: (k, 0) for k, cell in enumerate(cells)}


def _cluster(where):
    return Cluster(dict(where), {(r, c): p for p, (r, c, _) in where.items()}, [])


def test_a_turned_cluster_is_laid_where_its_frame_pieces_are():
    frame = _frame(4, 5)
    truth = {**{pid: cell for cell, (pid, _) in frame.items()}, 100: (1, 1), 101: (1, 2), 102: (2, 3)}
    # the cluster as grown: its own grid, a quarter turn off the frame's, every orientation with it
    where = {pid: (*rotate_cell(r, c, 3), 3) for pid, (r, c) in truth.items()}
    laid = cluster_in_grid(_cluster(where), frame, 2)
    assert laid == {(1, 1): (100, 0), (1, 2): (101, 0), (2, 3): (102, 0)}


def test_a_part_joined_wrongly_is_laid_by_its_own_frame_pieces():
    frame = _frame(5, 6)
    at = {cell: pid for cell, (pid, _) in frame.items()}
    # top rows right; the bottom rows joined one column off in the cluster
    where = {at[(0, c)]: (0, c, 0) for c in range(6)}
    where[200] = (1, 2, 0)
    where.update({at[(4, c)]: (4, c + 1, 0) for c in range(6)})
    where[201] = (3, 4, 0)                      # truly at (3, 3): laid by the bottom row's shift
    where[202] = (2, 3, 0)                      # as near the top row's pieces as the bottom row's: left out
    laid = cluster_in_grid(_cluster(where), frame, 2)
    assert laid == {(1, 2): (200, 0), (3, 3): (201, 0)}


def test_too_few_frame_pieces_lay_nothing():
    frame = _frame(4, 4)
    at = {cell: pid for cell, (pid, _) in frame.items()}
    where = {at[(0, 1)]: (0, 1, 0), 300: (1, 1, 0)}
    assert cluster_in_grid(_cluster(where), frame, 2) == {}
    assert cluster_in_grid(_cluster(where), frame, 1) == {(1, 1): (300, 0)}


def test_the_order_fills_next_to_placed_pieces_first():
    fixed = {(0, 0), (0, 1), (0, 2), (2, 2)}
    order = constrained_order(fixed, [(1, 0), (1, 1), (1, 2), (2, 0), (2, 1)])
    assert order[0] == (1, 2)                  # two decided neighbours: above and below
    assert sorted(order) == [(1, 0), (1, 1), (1, 2), (2, 0), (2, 1)]


def _grid_cluster(rows, cols, cells):
    """A cluster holding ``cells`` of a rows x cols grid, each piece upright, its flat sides on the border."""
    where = {r * cols + c: (r, c, 0) for r, c in cells}
    flats = {r * cols + c: sorted(border_directions(r, c, rows, cols)) for r, c in cells}
    return _cluster(where), flats


class _NoBar:
    """A cost under which every mating can be."""

    def __call__(self, a, b):
        return 1.0


def test_a_cluster_with_a_corner_fits_one_way_up_to_the_grids_half_turn():
    block = [(r, c) for r in range(2) for c in range(4)]
    cl, flats = _grid_cluster(3, 5, block)
    ways = grid_placements(cl, 3, 5, flats)
    assert len(ways) == 2                       # at the top left, or turned half round at the bottom right
    assert ways[1] in grid_symmetric(ways[0], 3, 5)
    laid = laid_in_cells([cl], 3, 5, flats, _NoBar())
    assert sorted(laid) in (block, sorted((2 - r, 4 - c) for r, c in block))


def test_a_small_corner_block_fits_every_corner_and_is_not_laid():
    cl, flats = _grid_cluster(4, 6, [(0, 0), (0, 1), (1, 0), (1, 1)])
    assert len(grid_placements(cl, 4, 6, flats)) == 4    # turned, it fits each of the four corners
    assert laid_in_cells([cl], 4, 6, flats, _NoBar()) == {}


def test_a_cluster_along_one_border_only_slides_and_is_not_laid():
    cl, flats = _grid_cluster(4, 6, [(0, 2), (0, 3), (1, 2), (1, 3)])
    ways = grid_placements(cl, 4, 6, flats, misread=0)
    assert len(ways) == 8                       # 3 places along the top, 3 along the bottom, 1 on each side
    assert laid_in_cells([cl], 4, 6, flats, _NoBar()) == {}


def test_the_second_cluster_is_laid_beside_the_first_where_it_fits():
    first, flats = _grid_cluster(3, 4, [(0, 0), (0, 1), (1, 0), (1, 1), (2, 0), (2, 1)])
    second, more = _grid_cluster(3, 4, [(0, 2), (0, 3), (1, 2), (1, 3), (2, 2), (2, 3)])
    laid = laid_in_cells([first, second], 3, 4, {**flats, **more}, _NoBar())
    assert len(laid) == 12 and len({p for p, _ in laid.values()}) == 12
    ok = all(laid[(r, c)] == (r * 4 + c, 0) for r in range(3) for c in range(4))
    turned = all(laid[(2 - r, 3 - c)] == (r * 4 + c, 2) for r in range(3) for c in range(4))
    assert ok or turned


def test_a_corner_read_as_an_edge_piece_is_laid_once_misread_is_allowed():
    block = [(r, c) for r in range(2) for c in range(4)]
    cl, flats = _grid_cluster(3, 5, block)
    flats[0] = [TOP]                            # the corner's left side not seen as flat
    assert grid_placements(cl, 3, 5, flats, misread=0) == []
    assert len(grid_placements(cl, 3, 5, flats, misread=1)) == 2
    flats[1] = []                               # a second piece misread
    assert grid_placements(cl, 3, 5, flats, misread=1) == []


def test_the_grids_turns_onto_itself():
    cells = {(0, 0): (7, 0), (1, 2): (8, 3)}
    half = grid_symmetric(cells, 3, 4)[1]
    assert half == {(2, 3): (7, 2), (1, 1): (8, 1)}
    assert len(grid_symmetric(cells, 3, 3)) == 4
    quarter = grid_symmetric({(0, 0): (7, 0)}, 3, 3)[2]
    assert quarter == {(0, 2): (7, 1)}          # the top left corner turned a quarter clockwise: the top right


@pytest.mark.slow
def test_alike_pictured_pieces_whose_frame_comes_out_wrong_are_solved_from_their_clusters(tmp_path):
    # the frame and interior filled together find a wrong frame cheaper than the frame cycle's right one, and the
    # interior then scrambled; the clusters of the surest matings hold 68 pieces all right, frame pieces included
    synth = make_synth(SynthConfig(cut=CutConfig(8, 13, similar=True),
                                   scan=ScanConfig(px=150.0, per_sheet=30, picture="astronaut", background="green"),
                                   seed=1))
    synth.write(tmp_path, workers=2)
    pieces = list(extract_pieces(collect_inputs([str(tmp_path)])[0], workers=2).solution.pieces)
    asm = assemble(pieces, AssemblyConfig(), workers=2)
    assert asm.solution.stats["assembly"]["seeded"]["kept"] == "laid_in"
    assert score(asm.solution, synth.truth, truth_dir=tmp_path).perfect


class _DearBetween:
    """Matings across columns 1 | 2 cost 5, the rest 1."""

    def __init__(self, column_of):
        self.column_of = column_of

    def __call__(self, a, b):
        return 5.0 if {self.column_of[a[0]], self.column_of[b[0]]} == {1, 2} else 1.0


def test_a_cluster_joined_wrongly_is_cut_where_its_matings_are_dearest():
    where = {r * 4 + c: (r, c, 0) for r in range(3) for c in range(4)}
    cl = _cluster(where)
    cl.cells.update({(r, c): p for p, (r, c, _) in where.items()})
    parts = split_at_dearest(cl, _DearBetween({p: c for p, (_, c, _) in where.items()}), {p: [] for p in where})
    assert [sorted(c for _, c, _ in part.where.values()) for part in parts] == [[0, 0, 0, 1, 1, 1], [2, 2, 2, 3, 3, 3]]


def test_a_cluster_too_wide_for_the_grid_is_laid_in_by_its_parts():
    # a 3 x 4 block whose right half was joined one row too low: 4 rows tall, it fits a 3 x 4 grid no way
    left, flats = _grid_cluster(3, 4, [(r, c) for r in range(3) for c in range(2)])
    right, more = _grid_cluster(3, 4, [(r, c) for r in range(3) for c in range(2, 4)])
    where = {**left.where, **{p: (r + 1, c, o) for p, (r, c, o) in right.where.items()}}
    joined = _cluster(where)
    flats = {**flats, **more}
    assert grid_placements(joined, 3, 4, flats) == []
    cost = _DearBetween({p: c for p, (_, c, _) in where.items()})
    laid = laid_in_cells([joined], 3, 4, flats, cost)
    ok = all(laid.get((r, c)) == (r * 4 + c, 0) for r in range(3) for c in range(4))
    turned = all(laid.get((2 - r, 3 - c)) == (r * 4 + c, 2) for r in range(3) for c in range(4))
    assert ok or turned
    assert laid_in_cells([joined], 3, 4, flats, cost, splits=0) == {}
