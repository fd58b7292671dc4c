import numpy as np
import pytest

from jigsolve.assemble.greedy import greedy_cells, median_best, rival_normalised, side_cost_matrix, starts
from jigsolve.assemble.interior import adjacent_matings
from jigsolve.assemble.sides import BIG, BOTTOM, LEFT, OPPOSITE, RIGHT, STEP, TOP, PairCost, facing
from jigsolve.assemble.solve import mutual_matings
from jigsolve.match import all_pairs
from jigsolve.vision import collect_inputs, extract_pieces


def _planted(rows, cols, seed):
    """A side cost matrix whose true matings cost 0.1 and every other pair 0.5 to 1 (flat sides: inf), the
    pieces turned at random; and the true matings as a set of side pairs."""
    rng = np.random.default_rng(seed)
    n = rows * cols
    turn = rng.integers(0, 4, n)
    m = rng.uniform(0.5, 1.0, (4 * n, 4 * n)).astype(np.float32)
    m = np.minimum(m, m.T)
    flat = np.zeros((n, 4), bool)
    true = set()
    for i in range(n):
        r, c = divmod(i, cols)
        for d in (LEFT, BOTTOM, RIGHT, TOP):
            rr, cc = r + STEP[d][0], c + STEP[d][1]
            side = 4 * i + facing(int(turn[i]), d)
            if not (0 <= rr < rows and 0 <= cc < cols):
                flat[i, facing(int(turn[i]), d)] = True
                m[side, :] = m[:, side] = np.inf
            else:
                j = rr * cols + cc
                true.add(frozenset((side, 4 * j + facing(int(turn[j]), OPPOSITE[d]))))
    for pair in true:
        a, b = tuple(pair)
        m[a, b] = m[b, a] = 0.1
    return m, flat, true


def _matings(cells):
    return {frozenset((4 * a[0] + a[1], 4 * b[0] + b[1])) for a, b, _ in adjacent_matings(cells)}


@pytest.mark.parametrize("rows, cols, seed", [(4, 6, 0), (5, 5, 1), (3, 8, 2)])
def test_the_grid_grown_surest_first_is_the_planted_one(rows, cols, seed):
    m, flat, true = _planted(rows, cols, seed)
    cells = greedy_cells(m, flat, rows, cols, cap=0.3)
    assert len(cells) == rows * cols
    shape = (max(r for r, _ in cells) + 1, max(c for _, c in cells) + 1)
    assert shape in ((rows, cols), (cols, rows))
    assert _matings(cells) == true


def test_a_true_mating_that_cannot_be_is_taken_at_the_cap():
    """Vision misreads a side: its true mating scores "cannot be".  Capped, the grid still grows right; left
    impossible, the two pieces cannot sit side by side and the grid comes out otherwise."""
    rows, cols = 5, 6
    m, flat, true = _planted(rows, cols, 3)
    misread = sorted(tuple(sorted(p)) for p in true)[::7][:3]
    for a, b in misread:
        m[a, b] = m[b, a] = np.inf
    assert _matings(greedy_cells(m, flat, rows, cols, cap=0.3)) == true
    assert _matings(greedy_cells(m, flat, rows, cols, cap=np.inf)) != true


def test_costs_over_their_rivals():
    """Each mating over the geometric mean of its two sides' second best costs; a side with one candidate is
    measured by it, one with none left as it is; the same whatever the scores' unit."""
    inf = np.inf
    m = np.array([[inf, 1.0, 2.0, 4.0],
                  [1.0, inf, 8.0, inf],
                  [2.0, 8.0, inf, inf],
                  [4.0, inf, inf, inf]], np.float32)
    second = np.array([2.0, 8.0, 8.0, 4.0])
    expect = m / np.sqrt(np.outer(second, second))
    assert np.allclose(rival_normalised(m), expect)
    assert np.isinf(rival_normalised(m)[0, 0])
    assert np.allclose(rival_normalised(10 * m), rival_normalised(m))
    assert median_best(rival_normalised(m)) == pytest.approx(np.median(np.min(expect, axis=1)))
    assert median_best(np.full((4, 4), inf, np.float32)) == 1.0


def test_flat_sides_bound_the_grid():
    """A 4 x 6 grows as 4 x 6 (or turned), never past the rows its flat sides close."""
    m, flat, _ = _planted(4, 6, 4)
    cells = greedy_cells(m, flat, 4, 6, cap=0.3)
    rows = {r for r, _ in cells}
    cols = {c for _, c in cells}
    assert sorted((len(rows), len(cols))) == [4, 6]


@pytest.fixture(scope="module")
def synth_cost(small_synth, tmp_path_factory):
    folder = tmp_path_factory.mktemp("greedy")
    small_synth.write(folder)
    pieces = list(extract_pieces(collect_inputs([str(folder)])[0]).solution.pieces)
    return pieces, PairCost(pieces, all_pairs(pieces))


def test_the_side_cost_matrix_is_the_pair_cost(synth_cost):
    pieces, cost = synth_cost
    ids = [p.id for p in pieces]
    m, flat = side_cost_matrix(ids, cost)
    for i, a in enumerate(ids):
        assert list(flat[i]) == [k in cost.flats(a) for k in range(4)]
        for j, b in enumerate(ids):
            for k in range(4):
                for q in range(4):
                    want = cost((a, k), (b, q))
                    got = m[4 * i + k, 4 * j + q]
                    assert (got == np.inf) if want >= BIG else got == pytest.approx(want, rel=1e-5)


def test_the_side_cost_matrix_takes_the_verification_loops_word(synth_cost):
    pieces, cost = synth_cost
    ids = [p.id for p in pieces]
    m, _ = side_cost_matrix(ids, cost)
    a, b = np.unravel_index(np.argmin(np.where(np.isfinite(m), m, np.inf)), m.shape)
    side_a, side_b = (ids[a // 4], a % 4), (ids[b // 4], b % 4)
    cost.reject(side_a, side_b)
    try:
        assert side_cost_matrix(ids, cost)[0][a, b] == np.inf
        cost.overrides.clear()
        cost.confirm(side_a, side_b)
        m2, _ = side_cost_matrix(ids, cost)
        assert m2[a, b] == 0.0 and np.isinf(np.delete(m2[a], b)).all() and np.isinf(np.delete(m2[:, b], a)).all()
    finally:
        cost.overrides.clear()
        cost.confirmed.clear()


def test_mutual_matings_counts_the_placed_mutual_best_pairs(synth_cost):
    pieces, cost = synth_cost
    a = next((p.id, k) for p in pieces for k in range(4) if cost.mutual_best((p.id, k)) is not None)
    b = cost.mutual_best(a)
    # a beside b, each turned so that the two sides face each other
    cells = {(0, 0): (a[0], (a[1] - RIGHT) % 4), (0, 1): (b[0], (b[1] - LEFT) % 4)}
    assert mutual_matings(cells, cost) == 1
    cells[(0, 1)] = (b[0], (b[1] - LEFT + 1) % 4)
    assert mutual_matings(cells, cost) == 0


def test_the_first_pieces_are_interior_ones_whose_sides_are_mutual_best():
    m, flat, _ = _planted(4, 5, 5)
    first = starts(m, flat, 3)
    assert len(set(first)) == 3 and not flat[first].any()
    # every side of the planted interior pieces is its mate's best: the first in the matrix's order lead
    assert first == [i for i in range(20) if not flat[i].any()][:3]


def test_the_parts_held_by_mutual_best_matings_are_kept_by_size():
    from jigsolve.assemble.greedy import _segments
    cells = {(0, c): (c, 0) for c in range(5)}
    links = [((0, 0), (0, 1)), ((0, 1), (0, 2)), ((0, 3), (0, 4))]
    assert set(_segments(cells, links, 3)) == {(0, 0), (0, 1), (0, 2)}
    assert set(_segments(cells, links, 2)) == set(cells)
    assert _segments(cells, [], 2) == {}
