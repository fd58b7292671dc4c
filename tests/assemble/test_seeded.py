"""The interior filled around the surest clusters: laying a cluster into the frame's grid, and the fill order."""

from __future__ import annotations

from jigsolve.assemble.clusters import Cluster, rotate_cell
from jigsolve.assemble.interior import constrained_order
from jigsolve.assemble.solve import cluster_in_grid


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
