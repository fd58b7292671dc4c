from dataclasses import replace

import numpy as np
import pytest

from jigsolve.assemble import AssemblyConfig, assemble, solve_atsp_exact, solve_atsp_heuristic
from jigsolve.assemble.frame import frame_sides, grid_from_counts, tour_cost
from jigsolve.assemble.pose import fit_rigid
from jigsolve.assemble.solve import frame_cell_sequence, frame_orientation, frame_positions
from jigsolve.assemble.interior import BeamConfig, count_big
from jigsolve.assemble.sides import BIG
from jigsolve.match import MatchConfig
from jigsolve.score import score, score_fragments
from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
from jigsolve.vision import collect_inputs, extract_pieces


def _planted(n, seed=0):
    rng = np.random.default_rng(seed)
    M = rng.uniform(0.5, 1.0, (n, n))
    perm = rng.permutation(n)
    for k in range(n):
        M[perm[k], perm[(k + 1) % n]] = 0.01
    return M, 0.01 * n


def _brute(M):
    from itertools import permutations
    n = len(M)
    return min(tour_cost(M, [0, *p]) for p in permutations(range(1, n)))


@pytest.mark.parametrize("n", [5, 7])
def test_exact_atsp_is_optimal(n):
    rng = np.random.default_rng(n)
    M = rng.uniform(0, 1, (n, n))
    tour = solve_atsp_exact(M, 10)
    assert sorted(tour) == list(range(n))
    assert tour_cost(M, tour) == pytest.approx(_brute(M))


def test_heuristic_finds_a_planted_cycle():
    M, best = _planted(40, 3)
    assert tour_cost(M, solve_atsp_heuristic(M)) == pytest.approx(best)
    assert tour_cost(M, solve_atsp_exact(M, 20)) == pytest.approx(best)


def test_frame_sides_and_orientation():
    assert frame_sides([3]) == (2, 0)          # top-row edge, upright: out = right, in = left
    assert frame_sides([3, 0]) == (2, 1)       # top-left corner: out = right, in = bottom
    with pytest.raises(ValueError, match="opposite"):
        frame_sides([0, 2])
    assert frame_orientation([3, 0], (3, 0)) == 0   # an upright top-left corner stays upright
    assert frame_orientation([0], (3,)) == 1        # flat side 0 must face the top
    seq = frame_cell_sequence(3, 4)
    assert len(seq) == 2 * (3 + 4) - 4 and seq[0][0] == (0, 0) and seq[3][0] == (0, 3)
    assert grid_from_counts(38, 104) == (8, 13)


def test_fit_rigid_with_and_without_mirror():
    src = np.array([[0, 0], [0, 10], [10, 10], [10, 0.0]])
    th = 0.4
    R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    T = fit_rigid(src, src @ R.T + 5)
    np.testing.assert_allclose(T[:, :2], R, atol=1e-9)
    Tm = fit_rigid(src, src @ (R @ np.diag([-1.0, 1.0])).T, mirror=True)
    assert np.linalg.det(Tm[:, :2]) == pytest.approx(-1.0)


def test_fit_rigid_many_recovers_each_motion_of_a_batch():
    # 50 quadrilaterals, each moved by its own rotation (or reflection, every third) and shift: every motion found
    from jigsolve.assemble.pose import fit_rigid_many

    rng = np.random.default_rng(0)
    src = rng.uniform(0, 100, (50, 4, 2))
    th = rng.uniform(-np.pi, np.pi, 50)
    mirror = np.arange(50) % 3 == 0
    R = np.stack([np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]) for a in th])
    R[mirror] = R[mirror] @ np.diag([-1.0, 1.0])
    t = rng.uniform(-50, 50, (50, 2))
    dst = src @ np.swapaxes(R, 1, 2) + t[:, None]
    T = fit_rigid_many(src, dst, mirror)
    np.testing.assert_allclose(T[:, :, :2], R, atol=1e-9)
    np.testing.assert_allclose(T[:, :, 2], t, atol=1e-7)
    # a reflection asked of points that were rotated: the best reflection, not the rotation
    wrong = fit_rigid_many(src[:1], src[:1] @ R[1].T, np.array([True]))
    assert np.linalg.det(wrong[0, :, :2]) == pytest.approx(-1.0)


@pytest.mark.parametrize("back", [False, True])
def test_synthetic_puzzle_is_solved_perfectly(tmp_path, back):
    synth = make_synth(SynthConfig(cut=CutConfig(5, 7), scan=ScanConfig(px=150, per_sheet=12, back=back), seed=5))
    synth.write(tmp_path)
    res = extract_pieces(collect_inputs([str(tmp_path)])[0])
    from dataclasses import replace
    pieces = [replace(p, back=back) for p in res.solution.pieces]
    asm = assemble(pieces)
    assert asm.complete and asm.messages == []
    sc = score(asm.solution, synth.truth, truth_dir=tmp_path, allow_mirror=back)
    assert sc.perfect, sc.as_dict()
    assert all(pl.mirrored == back for pl in asm.solution.puzzles[0].placements)
    _poses_agree_with_the_truth(asm.solution, synth.truth, tmp_path)


def _posed(transform, points):
    t = np.asarray(transform)
    return np.asarray(points, float) @ t[:, :2].T + t[:, 2]


def _poses_agree_with_the_truth(sol, truth, truth_dir, tolerance=0.03):
    """Each piece's corners, posed by the solution, lie where the truth poses them, up to one similarity
    transform of the whole picture (the grid's turn, scale and place), within ``tolerance`` of a cell."""
    from jigsolve.score import match_pieces

    match = match_pieces(sol, truth, truth_dir=truth_dir)
    s_t = {pl.piece: pl.transform for pl in sol.puzzles[0].placements}
    t_t = {pl.piece: pl.transform for pl in truth.puzzles[0].placements}
    sp, tp = sol.piece_by_id(), truth.piece_by_id()
    ids = [(s, t) for s, t in match.items() if s in s_t]
    a = np.array([_posed(s_t[s], [sp[s].centroid])[0] for s, _ in ids])
    b = np.array([_posed(t_t[t], [tp[t].centroid])[0] for _, t in ids])
    ca, cb = a.mean(0), b.mean(0)
    u, sv, vt = np.linalg.svd((b - cb).T @ (a - ca))
    rot = u @ vt                                   # a mirror allowed: backs are posed mirrored
    scale = sv.sum() / ((a - ca) ** 2).sum()
    def to_truth(p):
        return (np.asarray(p) - ca) @ (scale * rot).T + cb
    cell = float(truth.stats["piece_px"])
    assert len(ids) == len(tp)
    assert np.abs(to_truth(a) - b).max() < tolerance * cell
    for s, t in ids:
        mine, true = to_truth(_posed(s_t[s], sp[s].corners)), _posed(t_t[t], tp[t].corners)
        nearest = np.linalg.norm(mine[:, None] - true[None], axis=-1).min(axis=1)
        assert nearest.max() < tolerance * cell, (s, t, nearest)


def test_a_pose_moved_by_30_px_is_caught(tmp_path, small_synth):
    small_synth.write(tmp_path)
    pieces = list(extract_pieces(collect_inputs([str(tmp_path)])[0]).solution.pieces)
    sol = assemble(pieces).solution
    _poses_agree_with_the_truth(sol, small_synth.truth, tmp_path)
    from dataclasses import replace
    pz = sol.puzzles[0]
    moved = [replace(pl, transform=np.asarray(pl.transform) + [[0, 0, 30], [0, 0, 0]]) if k == 3 else pl
             for k, pl in enumerate(pz.placements)]
    bad = replace(sol, puzzles=(replace(pz, placements=tuple(moved)),))
    with pytest.raises(AssertionError):
        _poses_agree_with_the_truth(bad, small_synth.truth, tmp_path)


def test_missing_pieces_give_a_partial_solution(tmp_path):
    synth = make_synth(SynthConfig(cut=CutConfig(4, 5), scan=ScanConfig(px=150, per_sheet=20), seed=6))
    synth.write(tmp_path)
    pieces = list(extract_pieces(collect_inputs([str(tmp_path)])[0]).solution.pieces)
    interior = [p for p in pieces if p.kind == "interior"]
    asm = assemble([p for p in pieces if p.id != interior[0].id], AssemblyConfig(rows=4, cols=5))
    assert not asm.complete
    assert any("cells left empty" in m or "interior pieces for" in m for m in asm.messages)


def test_frame_beam_holds_the_corners_in_place():
    from jigsolve.assemble.frame import frame_beam

    rows, cols = 4, 6
    n = 2 * (rows + cols) - 4
    rng = np.random.default_rng(1)
    order = rng.permutation(n)            # the true cycle
    is_corner = np.zeros(n, bool)
    is_corner[order[[0, cols - 1, cols + rows - 2, 2 * cols + rows - 3]]] = True
    M = rng.uniform(0.5, 1.0, (n, n))
    for k in range(n):
        M[order[k], order[(k + 1) % n]] = 0.01
    # a cheaper cycle that puts two corners next to each other: what the plain ATSP would prefer
    M[order[0], order[cols - 1]] = 0.0
    tour = frame_beam(M, is_corner, rows, cols)
    pos = sorted(tour.index(int(c)) for c in np.flatnonzero(is_corner))
    start = tour.index(int(order[0]))
    assert tour[start:] + tour[:start] == [int(x) for x in order]
    assert [(p - pos[0]) % n for p in pos] == [0, cols - 1, cols + rows - 2, 2 * cols + rows - 3]
    assert frame_beam(M[:-1, :-1], is_corner[:-1], rows, cols) is None  # pieces do not fit the grid


def test_swap_repair_undoes_a_swap(tmp_path):
    from jigsolve.assemble.interior import repair_by_swaps, total_cost
    from jigsolve.assemble.sides import PairCost
    from jigsolve.assemble.solve import frame_cell_sequence
    from jigsolve.match import all_pairs

    synth = make_synth(SynthConfig(cut=CutConfig(4, 5), scan=ScanConfig(px=150, per_sheet=20), seed=8))
    synth.write(tmp_path)
    pieces = list(extract_pieces(collect_inputs([str(tmp_path)])[0]).solution.pieces)
    asm = assemble(pieces, AssemblyConfig(repair=False))
    assert asm.complete
    cost = PairCost(pieces, all_pairs(pieces))
    good = total_cost(asm.cells, cost)
    a, b = (1, 1), (2, 3)
    bad = dict(asm.cells)
    bad[a], bad[b] = asm.cells[b], asm.cells[a]
    assert total_cost(bad, cost) > good
    frame = {cell for cell, _ in frame_cell_sequence(4, 5)}
    fixed, swaps = repair_by_swaps(bad, cost, frame)
    assert swaps >= 1 and total_cost(fixed, cost) == pytest.approx(good)
    assert fixed[a] == asm.cells[a] and fixed[b] == asm.cells[b]


@pytest.mark.slow
def test_frame_pieces_missing_every_present_piece_in_its_cell(tmp_path):
    # A corner and two edge pieces gone (no frame cycle exists): with the grid given, frame and
    # interior are filled together, and each present piece lands in its own cell.
    synth = make_synth(SynthConfig(cut=CutConfig(5, 6), scan=ScanConfig(px=150, per_sheet=30), seed=2))
    synth.write(tmp_path)
    pieces = list(extract_pieces(collect_inputs([str(tmp_path)])[0]).solution.pieces)
    gone = {[p for p in pieces if p.kind == "corner"][1].id, *[p.id for p in pieces if p.kind == "edge"][2:4],
            [p for p in pieces if p.kind == "interior"][3].id}
    present = [p for p in pieces if p.id not in gone]
    asm = assemble(present, AssemblyConfig(rows=5, cols=6))
    assert not asm.complete and any("frame cells have no piece" in m for m in asm.messages)
    sc = score(asm.solution, synth.truth, truth_dir=tmp_path)
    assert sc.puzzles[0].placed == len(present) == 26
    assert sc.puzzles[0].correct_cells == len(present), sc.as_dict()
    with pytest.raises(ValueError, match=r"give the grid \(rows and cols\)"):
        from jigsolve.assemble.frame import assemble_frame
        from jigsolve.assemble.sides import PairCost
        from jigsolve.match import all_pairs
        cost = PairCost(present, all_pairs(present))
        assemble_frame([p.id for p in present if p.kind != "interior"],
                       {p.id for p in present if p.kind == "corner"}, cost)


def _written(folder, cut, per_sheet, seed):
    """A synthetic puzzle at 150 px written to ``folder`` and read back: (synth, its pieces as vision finds them)."""
    synth = make_synth(SynthConfig(cut=cut, scan=ScanConfig(px=150, per_sheet=per_sheet), seed=seed))
    synth.write(folder)
    return synth, list(extract_pieces(collect_inputs([str(folder)])[0]).solution.pieces)


@pytest.mark.slow
def test_extra_pieces_from_another_puzzle_and_a_piece_scanned_twice(tmp_path):
    from dataclasses import replace

    a, pa = _written(tmp_path / "a", CutConfig(5, 6), 30, seed=2)
    b, pb = _written(tmp_path / "b", CutConfig(4, 5), 20, seed=9)
    extra = [replace(p, id=1000 + k) for k, p in
             enumerate([p for p in pb if p.kind == "interior"][:2] + [p for p in pb if p.kind == "edge"][:1])]
    twice = replace([p for p in pa if p.kind == "interior"][0], id=2000)
    for pieces, strangers in ((pa + extra, {1000, 1001, 1002}), (pa + [twice], {2000})):
        asm = assemble(pieces, AssemblyConfig(rows=5, cols=6))
        assert not asm.complete
        sc = score(asm.solution, a.truth, truth_dir=tmp_path / "a")
        assert sc.puzzles[0].correct_cells == 30, sc.as_dict()      # the puzzle's own pieces all in place
        # strangers are left over, or in clusters of their own after the grid (1000 and 1001 mate in b)
        left = {u["piece"] for u in asm.solution.unplaced}
        left |= {pl.piece for pz in asm.solution.puzzles[1:] for pl in pz.placements}
        assert left == strangers or (strangers == {2000} and len(left) == 1), asm.solution.unplaced
        if strangers != {2000}:
            theirs = replace(asm.solution, puzzles=asm.solution.puzzles[1:])
            assert score_fragments(theirs, b.truth, truth_dir=tmp_path / "b").wrong == 0
        assert all(u["reason"] for u in asm.solution.unplaced)


def test_grid_order_closes_blocks_early():
    from jigsolve.assemble.solve import grid_order

    order = grid_order(4, 5)
    assert sorted(order) == [(r, c) for r in range(4) for c in range(5)]
    assert order[:4] == [(0, 0), (1, 0), (0, 1), (1, 1)]
    assert order[10:12] == [(2, 0), (2, 1)]


def test_mating_motion_and_loop_closure(tmp_path):
    from jigsolve.assemble.interior import grid_cost, loop_closure
    from jigsolve.assemble.sides import BIG, PairCost

    synth = make_synth(SynthConfig(cut=CutConfig(4, 5), scan=ScanConfig(px=150, per_sheet=20), seed=8))
    synth.write(tmp_path)
    pieces = list(extract_pieces(collect_inputs([str(tmp_path)])[0]).solution.pieces)
    asm = assemble(pieces)
    assert asm.complete
    from jigsolve.match import all_pairs
    cost = PairCost(pieces, all_pairs(pieces))
    cells = asm.cells
    # a mating's motion and the reverse one undo each other
    (pid, o), (qid, qo) = cells[(1, 1)], cells[(1, 2)]
    a, b = (pid, (o + 2) % 4), (qid, qo % 4)   # (1, 1)'s right side, (1, 2)'s left side
    assert cost(a, b) < BIG
    t1, x1, y1 = cost.mating_motion(a, b)
    t2, x2, y2 = cost.mating_motion(b, a)
    assert t1 + t2 == pytest.approx(0.0, abs=1e-12)
    c, s = np.cos(t2), np.sin(t2)
    assert c * x1 - s * y1 + x2 == pytest.approx(0.0, abs=1e-9)
    assert s * x1 + c * y1 + y2 == pytest.approx(0.0, abs=1e-9)
    # round every 2 x 2 block of the solved puzzle the two routes agree closely ...
    errs = [loop_closure(cells.get, cost, (r, c), *cells[(r, c)], ((1, 1),))[0] for r in range(3) for c in range(4)]
    assert max(errs) < 0.01
    # ... and a piece turned half round in its cell (its sides still tab against blank) breaks them
    turned = dict(cells)
    for cell, (pid, o) in cells.items():
        if cell[0] in (1, 2) and cell[1] in (1, 2, 3):
            trial = {**cells, cell: (pid, (o + 2) % 4)}
            if all(cost(x, y) < BIG for x, y in _matings_at(trial, cell)):
                turned = trial
                break
    assert turned != cells, "no interior piece of this puzzle mates its neighbours turned half round"
    assert grid_cost(turned, cost) - total_cost_of(turned, cost) > grid_cost(cells, cost) - total_cost_of(cells, cost)


def _matings_at(cells, cell):
    from jigsolve.assemble.interior import adjacent_matings
    r, c = cell
    near = {k: v for k, v in cells.items() if abs(k[0] - r) + abs(k[1] - c) <= 1}
    return [(a, b) for a, b, _ in adjacent_matings(near)]


def total_cost_of(cells, cost):
    from jigsolve.assemble.interior import total_cost
    return total_cost(cells, cost)


@pytest.mark.slow
def test_similar_pieces_need_the_loop_closure(tmp_path):
    # --similar shapes: pair scores alone put the pieces wrong; with the 2 x 2 loop closure and the
    # whole grid filled at once the puzzle comes out perfect (seed 3: measured, see benchmarks/solve.py).
    from jigsolve.assemble.interior import BeamConfig

    synth = make_synth(SynthConfig(cut=CutConfig(5, 6, similar=True), scan=ScanConfig(px=150, per_sheet=20), seed=3))
    synth.write(tmp_path)
    pieces = list(extract_pieces(collect_inputs([str(tmp_path)])[0]).solution.pieces)
    plain = assemble(pieces, AssemblyConfig(beam=BeamConfig(loop_weight=0.0), whole_grid_kbest=0))
    assert not score(plain.solution, synth.truth, truth_dir=tmp_path).perfect
    asm = assemble(pieces)
    assert score(asm.solution, synth.truth, truth_dir=tmp_path).perfect
    assert asm.solution.stats["assembly"]["whole_grid"]["kept"]
    # the 6 x 5 turn of the whole grid filled in a worker process meanwhile: the same placements and costs
    two = assemble(pieces, workers=2)
    assert repr(two.solution.puzzles) == repr(asm.solution.puzzles)
    assert two.solution.stats["assembly"]["whole_grid"] == asm.solution.stats["assembly"]["whole_grid"]


@pytest.mark.slow
def test_a_frame_cell_filled_by_elimination_keeps_a_frame_piece(similar_pictured, tmp_path):
    # 8 x 13 --similar astronaut on white, seed 1 (benchmarks/solve.py --part picture): the clusters laid in by
    # their flat sides left one frame cell empty, elimination put the edge piece left over there, and the swap
    # repair, which took that cell for an interior one, traded it with an interior piece: 8 cells wrong
    synth, pieces = similar_pictured(8, 13, 1, "white")
    asm = assemble(pieces, AssemblyConfig(), workers=2)
    assert asm.solution.stats["assembly"]["seeded"]["kept"] == "laid_in"
    kinds = {p.id: p.kind for p in asm.solution.pieces}
    frame = frame_positions(8, 13)
    assert all((kinds[pid] != "interior") == (cell in frame) for cell, (pid, _) in asm.cells.items())
    assert score(asm.solution, synth.truth, truth_dir=tmp_path).perfect


@pytest.mark.slow
def test_real_photos_of_toystory_48_are_assembled_whole(shared_data):
    """Real photos (4 of them, 48 pieces on black): the grid comes out 6 x 8, complete, with no impossible
    mating and the picture cue used, as the solution judged right by eye in benchmarks/solve.py."""
    pieces = list(extract_pieces(collect_inputs([str(shared_data / "toystory-48")])[0], workers=2).solution.pieces)
    asm = assemble(pieces, AssemblyConfig(), workers=2)
    info = asm.solution.stats["assembly"]
    assert asm.complete, asm.messages
    assert sorted((info["rows"], info["cols"])) == [6, 8] and info["impossible_matings"] == 0
    assert info["picture"]["used"] and info["either_kind_sides"] == 0
    assert len(asm.solution.puzzles[0].placements) == 48


@pytest.mark.slow
def test_photos_at_different_scales_are_brought_to_one(tmp_path):
    """One of two scans shrunk to 0.8 (a photo taken from farther away): the pieces' sides are brought to
    one scale, the puzzle comes out as from the unshrunk scans, and each pose carries its photo's scale;
    without it the sides of the two photos cannot mate."""
    import cv2
    from jigsolve.vision.pipeline import VisionConfig

    synth = make_synth(SynthConfig(cut=CutConfig(4, 5), scan=ScanConfig(px=150, per_sheet=10), seed=5))
    synth.write(tmp_path)
    plain = assemble(list(extract_pieces(collect_inputs([str(tmp_path)])[0]).solution.pieces))
    assert score(plain.solution, synth.truth, truth_dir=tmp_path).perfect
    sheet = tmp_path / "scan_002.png"
    cv2.imwrite(str(sheet), cv2.resize(cv2.imread(str(sheet)), None, fx=0.8, fy=0.8, interpolation=cv2.INTER_AREA))
    res = extract_pieces(collect_inputs([str(tmp_path)])[0])
    scales = res.solution.stats["vision"]["photo_scales"]
    assert scales[str(sheet)] / scales[str(tmp_path / "scan_001.png")] == pytest.approx(1 / 0.8, rel=0.02)
    assert any("another scale" in w for w in res.warnings)
    pieces = list(res.solution.pieces)
    asm = assemble(pieces)
    assert asm.complete
    turned = {(4 - 1 - r, 5 - 1 - c): v for (r, c), v in asm.cells.items()}
    assert {k: v[0] for k, v in plain.cells.items()} in ({k: v[0] for k, v in asm.cells.items()},
                                                         {k: v[0] for k, v in turned.items()})
    by_id = {p.id: p for p in pieces}
    for pl in asm.solution.puzzles[0].placements:
        assert np.sqrt(np.linalg.det(pl.transform[:, :2])) == pytest.approx(by_id[pl.piece].scale, rel=1e-6)
    off = extract_pieces(collect_inputs([str(tmp_path)])[0], VisionConfig(scale_tolerance=0))
    assert not assemble(list(off.solution.pieces)).complete


def test_an_edge_piece_taken_for_an_interior_one_leaves_a_gap_the_grid_is_found_round(tmp_path):
    """One edge piece's straight side classed a tab: 17 frame pieces fit no grid of 30, but the frame's longer
    runs make 5 x 6; frame and interior are filled together and the piece takes its cell by elimination.
    (Before, frame pieces were set aside until the runs matched: a 3 x 6 grid, neighbour accuracy 0.33.)"""
    from dataclasses import replace

    synth = make_synth(SynthConfig(cut=CutConfig(5, 6), scan=ScanConfig(px=150, per_sheet=30), seed=2))
    synth.write(tmp_path)
    pieces = list(extract_pieces(collect_inputs([str(tmp_path)])[0]).solution.pieces)
    edge = next(p for p in pieces if p.kind == "edge")
    k = next(i for i, s in enumerate(edge.sides) if s.kind == "flat")
    sides = list(edge.sides)
    sides[k] = replace(sides[k], kind="tab")
    asm = assemble([replace(p, sides=tuple(sides)) if p.id == edge.id else p for p in pieces])
    pz = asm.solution.puzzles[0]
    assert (pz.rows, pz.cols) == (5, 6) and any("longer runs make 5 x 6" in m for m in asm.messages)
    assert score(asm.solution, synth.truth, truth_dir=tmp_path).perfect


def test_a_grid_far_from_the_piece_count_says_to_give_it(tmp_path):
    """When the frame's corners make a grid far smaller (or larger) than the pieces need, the solver says
    so and asks for --rows / --cols; with the counts agreeing it says nothing of the kind."""
    from dataclasses import replace

    synth = make_synth(SynthConfig(cut=CutConfig(4, 5), scan=ScanConfig(px=130, per_sheet=20), seed=3))
    synth.write(tmp_path)
    pieces = list(extract_pieces(collect_inputs([str(tmp_path)])[0]).solution.pieces)
    hint = "give the grid with rows and cols"
    assert not any(hint in m for m in assemble(pieces).messages)
    inner = [p for p in pieces if p.kind == "interior"]
    extra = [replace(p, id=1000 + k) for k, p in enumerate(inner * 3)]   # 18 more pieces than the 20 cells
    asm = assemble(pieces + extra)
    assert any("4 x 5 grid, 20 cells for 38 pieces" in m and hint in m for m in asm.messages)
    assert not asm.complete


@pytest.mark.parametrize("n, frame, grid", [(513, 81, (19, 27)), (300, 62, (15, 20)), (300, 66, (15, 20)),
                                             (104, 34, (8, 13)), (48, 20, None), (513, 90, None), (97, 40, None)])
def test_the_grid_of_the_piece_count_whose_frame_fits_the_frame_pieces_found(n, frame, grid):
    """animals-513: 81 frame pieces and 513 in all; 19 x 27 needs 88 frame pieces (7 taken for interior ones),
    9 x 57 and 3 x 171 are far longer.  More frame pieces than a grid's frame, or a prime count: none."""
    from jigsolve.assemble.solve import grid_from_count

    assert grid_from_count(n, frame) == grid


def test_corners_far_from_the_count_give_way_to_the_counts_grid():
    """The frame's corners make 2 x 3 for 20 pieces whose 13 frame pieces fit 4 x 5 (one short): the grid
    becomes 4 x 5 with frame and interior filled together (every frame piece), and the message says why."""
    from types import SimpleNamespace

    from jigsolve.assemble.solve import AssemblyState, _grid_near_count

    flats = {p: [0] if p < 13 else [] for p in range(20)}     # 13 frame pieces, one set aside by the cycle
    st = AssemblyState([], AssemblyConfig(), (), None, frame_ids=list(range(12)), flats=flats,
                       cost=SimpleNamespace(mutual_fraction=1.0), unplaced=[{"piece": 12, "reason": "set aside"}])
    assert _grid_near_count(st, SimpleNamespace(rows=2, cols=3), 20)
    assert (st.rows, st.cols) == (4, 5) and st.gaps and st.frame is None
    assert st.frame_ids == list(range(13)) and st.unplaced == []      # the set-aside piece is back
    assert "corners make a 2 x 3 grid, 6 cells for 20 pieces; 4 x 5 = 20" in st.messages[0]
    assert st.messages[0].endswith("pieces 12 set aside from the frame included")
    st = AssemblyState([], AssemblyConfig(), (), None, flats={p: [0] if p < 8 else [] for p in range(20)})
    assert not _grid_near_count(st, SimpleNamespace(rows=2, cols=3), 20)    # 8 of 14: too short


@pytest.mark.parametrize("runs, rows, cols, counts_grid", [((17, 31, 7, 25), 19, 33, True),
                                                            ((25, 17, 25, 17), 19, 27, False)])
def test_a_frame_cycle_whose_opposite_runs_differ_gives_way_to_the_counts_grid(monkeypatch, runs, rows, cols,
                                                                               counts_grid):
    """animals-513 with 87 of its 88 frame pieces: the cycle's runs 17, 31, 7, 25 make 19 x 33, near enough
    to 513 cells to pass the count test, but opposite runs differ, so no rectangle holds that cycle; the grid
    of the count (19 x 27, one frame piece short) is taken.  A rectangular cycle keeps its own grid."""
    from types import SimpleNamespace

    from jigsolve.assemble import solve
    from jigsolve.assemble.frame import Frame

    frame = Frame(tuple(range(87)), rows, cols, 1.0, True, runs)
    monkeypatch.setattr(solve, "_frame_cycle", lambda *args: frame)
    st = solve.AssemblyState([None] * 513, AssemblyConfig(), (), None, frame_ids=list(range(87)),
                             flats={p: [0] if p < 87 else [] for p in range(513)},
                             cost=SimpleNamespace(mutual_fraction=1.0))
    assert solve.frame_stage(st) is None
    assert (st.rows, st.cols, st.gaps) == ((19, 27, True) if counts_grid else (rows, cols, False))


def test_the_stages_one_at_a_time(small_synth, tmp_path):
    """assemble() is its stages in order: each can be run and checked alone on the state it hands on."""
    from jigsolve.assemble.solve import (AssemblyState, elimination_stage, fill_stage, finish_stage, frame_stage,
                                         grid_stage, match_stage)
    from jigsolve.vision import collect_inputs, extract_pieces

    small_synth.write(tmp_path)
    pieces = list(extract_pieces(collect_inputs([str(tmp_path)])[0]).solution.pieces)
    st = AssemblyState(pieces, AssemblyConfig(), (), None)
    match_stage(st, 1, None)
    assert len(st.corners) == 4 and len(st.frame_ids) == 2 * (4 + 5) - 4 and len(st.interior) == 6
    grid_stage(st)
    assert not st.gaps and st.rows is None
    assert frame_stage(st) is None and {st.rows, st.cols} == {4, 5} and len(st.frame.cycle) == 14
    fill_stage(st, None)
    assert len(st.cells) == 20
    elimination_stage(st)
    asm = finish_stage(st)
    assert asm.complete and score(asm.solution, small_synth.truth, truth_dir=tmp_path).perfect


def _filled_state(synth, folder):
    """The assembly's state of ``synth``'s scans after the frame and the interior: (state, pieces)."""
    from jigsolve.assemble.solve import AssemblyState, fill_stage, frame_stage, grid_stage, match_stage

    synth.write(folder)
    pieces = list(extract_pieces(collect_inputs([str(folder)])[0]).solution.pieces)
    st = AssemblyState(pieces, AssemblyConfig(), (), None)
    match_stage(st, 1, None)
    grid_stage(st)
    frame_stage(st)
    fill_stage(st, None)
    return st, pieces


def test_an_interior_holding_an_impossible_mating_is_filled_again_wider(small_synth, tmp_path):
    """owl-300: with a few misread pieces the beam at KBEST 200 kept a scrambled interior; one holding a mating
    that cannot be is filled again with ``wider_kbest`` and the cheaper grid kept."""
    from jigsolve.assemble.interior import grid_cost
    from jigsolve.assemble.solve import wider_fill

    st, _ = _filled_state(small_synth, tmp_path)
    assert st.wider is None and not count_big(st.cells, st.cost)   # a clean interior is not filled again
    right = dict(st.cells)
    # an interior piece turned, so that it meets a neighbour tab against tab or blank against blank
    inside = [c for c in right if 0 < c[0] < st.rows - 1 and 0 < c[1] < st.cols - 1]
    cell, turned = next((c, (right[c][0], (right[c][1] + k) % 4)) for c in inside for k in (1, 2, 3)
                        if count_big({**right, c: (right[c][0], (right[c][1] + k) % 4)}, st.cost))
    st.cells[cell] = turned
    wider_fill(st, None)
    assert st.wider["kbest"] == 800 and st.wider["kept"] and st.cells == right
    assert st.wider["cost_after"] == pytest.approx(grid_cost(right, st.cost, st.beam_cfg), abs=1e-6)
    st.cells[cell] = turned
    st.wider = None
    st.cfg = replace(st.cfg, wider_kbest=st.beam_cfg.kbest)          # not wider than the beam: left as it is
    wider_fill(st, None)
    assert st.wider is None and st.cells[cell] == turned


def test_matings_that_cannot_be_say_why(small_synth, tmp_path):
    """owl-300's right grid held two matings "that cannot mate" whose sides were tab and blank: the pre-filter
    had set them aside (a misread corner). Each is now counted by its reason."""
    from jigsolve.assemble.solve import _impossible_message

    st, _ = _filled_state(small_synth, tmp_path)
    cost, kinds = st.cost, st.cost.kinds
    sides = [(p, k) for p in kinds for k in range(4)]
    flat = next(x for x in sides if kinds[x[0]][x[1]] == "flat")
    tabs = [x for x in sides if kinds[x[0]][x[1]] == "tab"]
    blanks = [x for x in sides if kinds[x[0]][x[1]] == "blank"]
    assert cost.why_not(flat, tabs[0]) == "flat"
    assert cost.why_not(*next((a, b) for a in tabs for b in tabs if a[0] != b[0] and cost(a, b) >= BIG)) == "kinds"
    unscored = next((a, b) for a in tabs for b in blanks if a[0] != b[0] and cost(a, b) >= BIG)
    assert cost.why_not(*unscored) == "unscored"
    cost.reject(tabs[0], blanks[0])
    assert cost.why_not(tabs[0], blanks[0]) == "verified"
    cells = dict(st.cells)
    inside = [c for c in cells if 0 < c[0] < st.rows - 1 and 0 < c[1] < st.cols - 1]
    turned = next(t for t in ({**cells, c: (cells[c][0], (cells[c][1] + k) % 4)} for c in inside for k in (1, 2, 3))
                  if count_big(t, cost))
    n = count_big(turned, cost)
    text = _impossible_message(turned, cost)
    assert text.startswith(f"{n} placed matings cannot mate (") and "vision misread those sides" in text
    assert "tab against tab" in text or "too unlike" in text


def test_a_frame_piece_the_grid_left_out_is_listed_not_lost(small_synth, tmp_path):
    """With frame and interior filled together the beam may leave a frame piece out (animals-513's corner
    piece 116, once no corner cell was free): it is unplaced with its reason, never silently dropped."""
    from jigsolve.assemble.solve import elimination_stage

    st, pieces = _filled_state(small_synth, tmp_path)
    corner = next(cell for cell in ((0, 0), (0, st.cols - 1)) if cell in st.cells)
    pid, _ = st.cells.pop(corner)
    st.cells[corner] = st.cells.pop((1, 1))       # its cell taken by an interior piece: nowhere for it to go
    elimination_stage(st)
    assert [u["piece"] for u in st.unplaced if u["reason"].startswith("frame piece left out")] == [pid]
    placed = {p for p, _ in st.cells.values()}
    assert placed | {u["piece"] for u in st.unplaced} == {p.id for p in pieces}


def test_one_misread_strip_piece_is_set_aside_not_taken_for_a_strip(small_synth, tmp_path):
    """atsmon-varon-572: one outline of two pieces, one lying on the other, has three straight sides.  With four
    corners and one such piece in 20 the puzzle is no strip: that piece is set aside and the grid solved, where
    before the whole set was assembled without a frame."""
    from dataclasses import replace

    small_synth.write(tmp_path)
    pieces = list(extract_pieces(collect_inputs([str(tmp_path)])[0]).solution.pieces)
    edge = next(p for p in pieces if p.kind == "edge")
    k = next(i for i, s in enumerate(edge.sides) if s.kind == "flat")
    sides = list(edge.sides)
    sides[(k + 2) % 4] = replace(sides[(k + 2) % 4], kind="flat")      # two opposite straight sides
    misread = [replace(p, sides=tuple(sides)) if p.id == edge.id else p for p in pieces]
    asm = assemble(misread, AssemblyConfig())
    stats = asm.solution.stats["assembly"]
    assert not stats.get("frame_free") and (stats["rows"], stats["cols"]) in ((4, 5), (5, 4))
    assert any(m.startswith(f"piece {edge.id}: three straight sides") for m in asm.messages)
    placed = [pl.piece for pz in asm.solution.puzzles for pl in pz.placements]
    assert len(placed) == 20 or [u["piece"] for u in asm.solution.unplaced] == [edge.id]


@pytest.mark.parametrize("make", [lambda: BeamConfig(kbest=0), lambda: BeamConfig(loop_weight=float("nan")),
                                  lambda: MatchConfig(top_k=0), lambda: AssemblyConfig(loop_closure="maybe")])
def test_configs_check_their_own_values(make):
    with pytest.raises(ValueError):
        make()


def test_the_last_free_cell_is_checked_like_any_other(tmp_path):
    """An interior piece swapped for another puzzle's: elimination puts the stranger in the free cell, and the
    solution must not claim to be complete."""
    from dataclasses import replace

    a, pa = _written(tmp_path / "a", CutConfig(4, 5), 20, seed=6)
    _, pb = _written(tmp_path / "b", CutConfig(4, 5), 20, seed=11)
    gone = [p for p in pa if p.kind == "interior"][0]
    stranger = replace([p for p in pb if p.kind == "interior"][0], id=1000)
    asm = assemble([p for p in pa if p.id != gone.id] + [stranger], AssemblyConfig(rows=4, cols=5))
    placed = {pl.piece for pl in asm.solution.puzzles[0].placements}
    assert 1000 in placed                          # the only piece left for the only free cell
    assert not asm.complete
    assert any("by elimination" in m and "fits" in m for m in asm.messages), asm.messages
    assert [d["piece"] for d in asm.solution.stats["assembly"]["doubtful"]] == [1000]
    # the true piece in its cell is no doubt
    right = assemble(pa, AssemblyConfig(rows=4, cols=5))
    assert right.complete and right.solution.stats["assembly"]["doubtful"] == []


def test_a_complete_grid_with_dear_matings_is_doubtful(tmp_path):
    """Exit 0 only when believable: a grid with two pieces swapped shows dear matings, the right one none, and
    a grid whose matings are dear beyond the share is not complete, with the matings listed."""
    from jigsolve.assemble.sides import PairCost
    from jigsolve.assemble.solve import dear_matings
    from jigsolve.match import all_pairs

    _, pa = _written(tmp_path / "a", CutConfig(4, 6), 24, seed=6)
    right = assemble(pa, AssemblyConfig())
    assert right.complete and right.solution.stats["assembly"]["dear_matings"] == []
    cost = PairCost(pa, all_pairs(pa))
    inner = [cell for cell, (pid, _) in right.cells.items() if 0 < cell[0] < 3 and 0 < cell[1] < 5]
    swapped = dict(right.cells)
    swapped[inner[0]], swapped[inner[-1]] = right.cells[inner[-1]], right.cells[inner[0]]
    dear = dear_matings(swapped, cost, 3.0)
    assert len(dear) >= 2 and dear == sorted(dear, key=lambda d: -d["ratio"]) and dear[0]["ratio"] > 3.0
    assert dear_matings(right.cells, cost, 3.0) == []
    strict = assemble(pa, AssemblyConfig(doubt=0.5))       # every mating "dear": the grid is doubtful
    assert not strict.complete and len(strict.solution.stats["assembly"]["dear_matings"]) > 2
    assert any("doubtful" in m and "placed matings cost over 0.5" in m for m in strict.messages), strict.messages


def test_a_lone_dear_mating_passes_only_when_its_sides_have_no_typical_mate_elsewhere(tmp_path):
    """One dear mating may be a misread side (it matches nothing well); one costing over 4 times a mate its
    side has elsewhere is a piece out of place (a --similar 8 x 13 on the lid had a block of pieces a row out
    of place and one dear mating, 5.2 medians against 0.78 elsewhere)."""
    from jigsolve.assemble.sides import PairCost
    from jigsolve.assemble.solve import believable_matings, dear_matings
    from jigsolve.match import all_pairs

    cfg = AssemblyConfig()
    assert believable_matings([{"ratio": 3.8, "elsewhere": 1.69}], 187, cfg) == ([], True)
    assert believable_matings([{"ratio": 3.8, "elsewhere": None}], 187, cfg) == ([], True)
    lone = [{"ratio": 5.2, "elsewhere": 0.78}]
    assert believable_matings(lone, 187, cfg) == (lone, False)
    assert believable_matings(lone, 187, AssemblyConfig(mate_elsewhere=10.0)) == ([], True)
    two = [{"ratio": 3.8, "elsewhere": 2.0, "blocked": True}] * 2
    assert believable_matings(two, 187, cfg) == (two, False)
    _, pa = _written(tmp_path / "a", CutConfig(4, 6), 24, seed=6)
    right = assemble(pa, AssemblyConfig())
    cand = all_pairs(pa)
    cost = PairCost(pa, cand)
    inner = [cell for cell in right.cells if 0 < cell[0] < 3 and 0 < cell[1] < 5]
    swapped = dict(right.cells)
    swapped[inner[0]], swapped[inner[-1]] = right.cells[inner[-1]], right.cells[inner[0]]
    dear = dear_matings(swapped, cost, 3.0, cand)
    assert any(d["ratio"] > 4 * d["elsewhere"] for d in dear)     # the swapped pieces' true mates, cheap
    assert sum(d["blocked"] for d in dear) >= 2                    # ... and they would rather mate them


def test_dear_matings_no_side_would_rather_leave_are_believable_up_to_a_share():
    """Template-cut pictured puzzles on white: a right grid holds two to five matings over 3 medians whose
    sides have better candidates only among sides placed in still better matings (a stable matching); a wrong
    grid holds blocked ones, a side of which a candidate would rather mate (docs/benchmarks.md, 2026-12-24)."""
    from jigsolve.assemble.solve import believable_matings

    cfg = AssemblyConfig()
    free = [{"ratio": 3.6, "elsewhere": 2.8, "blocked": False}, {"ratio": 3.3, "elsewhere": 1.4, "blocked": False}]
    assert believable_matings(free, 85, cfg) == ([], True)
    one = [*free, {"ratio": 5.1, "elsewhere": 1.5, "blocked": True}]
    assert believable_matings(one, 85, cfg) == ([], True)              # one blocked may be a misread side
    many = free * 5                                                     # 10 of 85: over 5 %, blocked or not
    assert believable_matings(many, 85, cfg) == (many, False)
    blocked = [dict(d, blocked=True) for d in free]
    assert believable_matings(blocked, 85, cfg) == (blocked, False)


def test_a_blocking_pair_is_a_candidate_that_would_rather_mate_the_side():
    from types import SimpleNamespace

    from jigsolve.assemble.confidence import blocking_pair

    # sides: 0 = (1, 0) placed against 1 = (2, 0) at cost 5; its candidate 2 = (3, 0) would cost 1 with it
    table = SimpleNamespace(piece=np.array([1, 2, 3, 4]), side=np.array([0, 0, 0, 0]))
    costs = {frozenset({(1, 0), (2, 0)}): 5.0, frozenset({(1, 0), (3, 0)}): 1.0, frozenset({(3, 0), (4, 0)}): 0.5}
    cand = SimpleNamespace(table=table, for_side=lambda i: [(1, 0.1), (2, 0.2)])

    class Cost:
        index = {(p, 0): p - 1 for p in (1, 2, 3, 4)}

        def __call__(self, a, b):
            return costs.get(frozenset({a, b}), 99.0)

    cost = Cost()
    assert not blocking_pair(cand, cost, {(3, 0): (4, 0)}, (1, 0), (2, 0))   # 3 holds a mate at 0.5 < 1
    assert blocking_pair(cand, cost, {}, (1, 0), (2, 0))                      # 3 is free: it would rather
    costs[frozenset({(3, 0), (4, 0)})] = 2.0
    assert blocking_pair(cand, cost, {(3, 0): (4, 0)}, (1, 0), (2, 0))       # 1 < 2: it would rather too


def test_every_mating_carries_its_margin_and_loops(tmp_path):
    """solution.json says how sure each mating is: a right grid's matings are each side's best with every loop
    closed; two interior pieces swapped leave matings whose margin is under 1 or whose loops stay open."""
    from jigsolve.assemble.confidence import puzzle_confidence
    from jigsolve.assemble.sides import PairCost
    from jigsolve.match import all_pairs

    _, pa = _written(tmp_path / "a", CutConfig(4, 6), 24, seed=6)
    right = assemble(pa, AssemblyConfig())
    conf = right.solution.stats["assembly"]["confidence"]
    assert len(conf) == 1 and conf[0]["count"] == 3 * 6 + 4 * 5 == len(conf[0]["matings"])
    assert conf[0]["sure"] == 1.0 and conf[0]["loops_closed"] == [15, 15] and conf[0]["dear"] == 0
    assert all(m["margin"] is None or m["margin"] > 1.0 for m in conf[0]["matings"])
    cost = PairCost(pa, all_pairs(pa))
    inner = [cell for cell in right.cells if 0 < cell[0] < 3 and 0 < cell[1] < 5]
    swapped = dict(right.cells)
    swapped[inner[0]], swapped[inner[-1]] = right.cells[inner[-1]], right.cells[inner[0]]
    wrong = puzzle_confidence(swapped, cost, all_pairs(pa))
    assert wrong["sure"] < 1.0 and wrong["loops_closed"][0] < 15
    moved = {swapped[inner[0]][0], swapped[inner[-1]][0]}
    unsure = [m for m in wrong["matings"] if m["margin"] is None or m["margin"] < 1.0]
    assert unsure and all(m["a"][0] in moved or m["b"][0] in moved for m in unsure)
    dear = [m for m in wrong["matings"] if m["cost"] is not None and m["cost"] > 3.0]
    assert dear and any(m["blocked"] for m in dear)                      # the moved pieces' mates would rather
    assert wrong["blocked"] == sum(m["blocked"] for m in dear) and conf[0]["blocked"] == 0
    assert all("blocked" not in m for m in conf[0]["matings"])           # only dear matings say


def test_the_beams_window_finds_the_same_neighbours_as_walking_back(tmp_path, small_synth, monkeypatch):
    # Each partial solution keeps its last placements (a row and a bit, row by row) so that the upper
    # neighbour is found at once; with a window of one every lookup walks back the parents instead.
    from jigsolve.assemble import interior

    def rank(order):
        return {cell: k for k, cell in enumerate(order)}

    assert interior.lookback(rank([(r, c) for r in range(3) for c in range(4)])) == 6   # the up-right diagonal
    assert interior.lookback(rank([(0, c) for c in range(50)]), most=8) == 2
    small_synth.write(tmp_path)
    pieces = list(extract_pieces(collect_inputs([str(tmp_path)])[0]).solution.pieces)

    def cells(asm):
        return [(p.piece, p.row, p.col, p.transform.tolist()) for p in asm.solution.puzzles[0].placements]

    fast = assemble(pieces)
    monkeypatch.setattr(interior, "lookback", lambda rank, most=512: 1)
    walked = assemble(pieces)
    assert cells(fast) == cells(walked)
    assert fast.solution.stats["assembly"]["total_cost"] == walked.solution.stats["assembly"]["total_cost"]


def test_the_frame_beam_widens_past_a_dead_end():
    """A 3 x 3 frame: corners 0-3, edge pieces 4-7, the true cycle 0 4 1 5 2 6 3 7 at cost 1 a mating.  A decoy,
    corner 0 to piece 7 at 0.1, leads to a dead end (piece 7 mates no corner after it).  One partial cycle
    kept takes the decoy and ends with a mating that cannot be; the beam 4 times as wide finds the true cycle
    (shining-500's black border pieces)."""
    from jigsolve.assemble.frame import FrameConfig, _cycle_with_corners
    from jigsolve.assemble.sides import BIG

    M = np.full((8, 8), BIG)
    cycle = [0, 4, 1, 5, 2, 6, 3, 7]
    for a, b in zip(cycle, cycle[1:] + cycle[:1]):
        M[a, b] = 1.0
    M[0, 7] = 0.1
    is_corner = np.arange(8) < 4
    beam_only = dict(exact_limit=0, beam_kbest=1)
    narrow = _cycle_with_corners(M, is_corner, (3, 3), FrameConfig(**beam_only, beam_max_kbest=1))
    assert narrow is not None and narrow[:2] == [0, 7]
    wide = _cycle_with_corners(M, is_corner, (3, 3), FrameConfig(**beam_only, beam_max_kbest=16))
    assert wide == cycle
    # the integer programme needs no width: it finds the true cycle with the narrowest beam
    assert _cycle_with_corners(M, is_corner, (3, 3), FrameConfig(beam_kbest=1, beam_max_kbest=1)) == cycle


def _corner_held_cycles(n: int, corners: list[int], places: list[int]):
    """Every cycle of n nodes from corners[0] with the other corners at ``places`` (brute force)."""
    from itertools import permutations

    edges = [i for i in range(n) if i not in corners]
    for cs in permutations(corners[1:]):
        for es in permutations(edges):
            seq, rest = [corners[0]] + [None] * (n - 1), iter(es)
            for q, c in zip(places, cs):
                seq[q] = c
            yield [x if x is not None else next(rest) for x in seq]


@pytest.mark.parametrize("rows, cols, seed", [(3, 3, 0), (3, 3, 1), (3, 4, 2), (4, 3, 3)])
def test_the_exact_corner_held_cycle_is_the_cheapest(rows, cols, seed):
    """corner_cycle_exact against brute force on random costs, where the unconstrained cycle is free to put
    corners side by side: the same cost, the corners at the frame's places."""
    from jigsolve.assemble.frame import corner_cycle_exact

    n = 2 * (rows + cols) - 4
    rng = np.random.default_rng(seed)
    M = rng.uniform(0.1, 1.0, (n, n))
    corners = sorted(rng.choice(n, 4, replace=False).tolist())
    M[corners[0], corners[1]] = M[corners[1], corners[2]] = 0.0    # cheap arcs no frame can take
    is_corner = np.isin(np.arange(n), corners)
    places = [cols - 1, cols + rows - 2, 2 * cols + rows - 3]
    best = min(tour_cost(M, t) for t in _corner_held_cycles(n, corners, places))
    # HiGHS takes about 5 s on the 10-cell frames here; a wide budget keeps a busy machine from cutting it short
    tour, optimal = corner_cycle_exact(M, is_corner, rows, cols, seconds=300.0)
    assert optimal and sorted(tour) == list(range(n))
    assert tour_cost(M, tour) == pytest.approx(best)
    assert sorted(tour.index(c) for c in corners) == [0, *places]
    assert corner_cycle_exact(M[:-1, :-1], is_corner[:-1], rows, cols) == (None, True)   # not one a cell


def test_the_corner_held_cycle_both_ways_round_in_threads_is_the_same():
    """The exact cycles of a 2 x 4 frame and its 4 x 2 turn, solved side by side in two threads, give the cycle
    they give one after the other: the cheapest with the corners at a 2 x 4 or 4 x 2 frame's places."""
    from jigsolve.assemble.frame import FrameConfig, _cycle_with_corners

    n = 8
    rng = np.random.default_rng(4)
    M = rng.uniform(0.1, 1.0, (n, n))
    is_corner = np.isin(np.arange(n), [0, 2, 5, 6])
    cfg = FrameConfig(corner_exact_seconds=300.0)
    one = _cycle_with_corners(M, is_corner, (2, 4), cfg)
    assert _cycle_with_corners(M, is_corner, (2, 4), cfg, workers=2) == one
    best = min(tour_cost(M, t) for R, C in ((2, 4), (4, 2))
               for t in _corner_held_cycles(n, [0, 2, 5, 6], [C - 1, C + R - 2, 2 * C + R - 3]))
    assert tour_cost(M, one) == pytest.approx(best)


class _TableCost:
    """A stand-in for PairCost: ``true`` pairs of sides cost 1, any other ``wrong``."""

    def __init__(self, true: set, wrong: float):
        self.true, self.wrong, self.median_best = true, wrong, 1.0

    def __call__(self, a, b):
        return 1.0 if (a, b) in self.true or (b, a) in self.true else self.wrong


def _upright_grid(rows: int, cols: int):
    """Piece r * cols + c in cell (r, c), upright, and the cost that makes exactly its seams true."""
    from jigsolve.assemble.interior import adjacent_matings

    cells = {(r, c): (r * cols + c, 0) for r in range(rows) for c in range(cols)}
    return cells, {(a, b) for a, b, _ in adjacent_matings(cells)}


def test_swap_repair_swaps_frame_pieces_that_cost_no_more_than_alike_seams():
    """Two frame pieces in each other's place, their seams 1.5 times a true one: no mating is a suspect (over
    three times the median), so only trying every pair of frame pieces finds the swap; a frame piece never
    swaps with an interior one."""
    from jigsolve.assemble.interior import repair_by_swaps

    truth, true = _upright_grid(3, 4)
    frame = {cell for cell, _ in frame_cell_sequence(3, 4)}
    bad = dict(truth)
    bad[(0, 1)], bad[(2, 2)] = truth[(2, 2)], truth[(0, 1)]
    fixed, swaps = repair_by_swaps(bad, _TableCost(true, 1.5), frame)
    assert swaps == 1 and fixed == truth
    mixed = dict(truth)
    mixed[(0, 1)], mixed[(1, 1)] = truth[(1, 1)], truth[(0, 1)]
    kept, swaps = repair_by_swaps(mixed, _TableCost(true, 5.0), frame)
    assert swaps == 0 and kept == mixed


def test_three_pieces_moved_round_across_the_frame():
    """An edge piece read as interior sits inside, an interior piece read as an edge piece in a frame cell, and
    the edge piece it pushed out in the next frame cell: no swap of two mends it (frame pieces swap among
    themselves), three moved round do; a right grid with a true mating that cannot be (a misread side) is left
    alone."""
    from jigsolve.assemble.interior import CappedCost, cycle_moves, repair_by_swaps

    truth, true = _upright_grid(4, 5)
    frame = {cell for cell, _ in frame_cell_sequence(4, 5)}
    cost = CappedCost.of(_TableCost(true, 50.0), 3.0)
    bad = dict(truth)
    bad[(1, 1)], bad[(0, 1)], bad[(0, 2)] = truth[(0, 2)], truth[(1, 1)], truth[(0, 1)]
    assert repair_by_swaps(bad, cost, frame)[0] != truth
    moved = dict(bad)
    assert cycle_moves(moved, cost, 3.0) == 1 and moved == truth
    assert repair_by_swaps(bad, cost, frame, reach=2)[0] == truth
    misread = _TableCost(true - {next(iter(sorted(true)))}, 50.0)
    right = dict(truth)
    assert cycle_moves(right, CappedCost.of(misread, 3.0), 3.0) == 0 and right == truth


def test_swap_repair_swaps_nearby_pieces_no_dear_mating_points_at():
    """Alike shapes: two interior pieces in each other's cells, their seams 1.5 times a true one, so no mating is
    a suspect.  Trying every pair of pieces two steps apart or nearer puts them back, side by side or one apart;
    pieces further apart are left to the far swaps (below)."""
    from jigsolve.assemble.interior import repair_by_swaps

    truth, true = _upright_grid(5, 7)
    frame = {cell for cell, _ in frame_cell_sequence(5, 7)}
    for a, b in (((1, 1), (1, 3)), ((2, 2), (3, 2)), ((1, 2), (2, 3))):
        bad = dict(truth)
        bad[a], bad[b] = truth[b], truth[a]
        assert repair_by_swaps(bad, _TableCost(true, 1.5), frame) == (bad, 0)
        assert repair_by_swaps(bad, _TableCost(true, 1.5), frame, reach=2, far_count=0) == (truth, 1)
    far = dict(truth)
    far[(1, 1)], far[(3, 4)] = truth[(3, 4)], truth[(1, 1)]
    assert repair_by_swaps(far, _TableCost(true, 1.5), frame, reach=2, far_count=0) == (far, 0)


def test_swap_repair_swaps_far_pieces_among_the_costliest():
    """Two interior pieces far apart in each other's cells (a 10 x 10 template puzzle on black came out so), no
    mating dear: the far swaps try every pair of the interior pieces whose matings cost most, at any distance,
    and put them back; without them (``far_count`` 0), or on the frame-only pass (``reach`` 0), they stay."""
    from jigsolve.assemble.interior import repair_by_swaps

    truth, true = _upright_grid(8, 9)
    frame = {cell for cell, _ in frame_cell_sequence(8, 9)}
    far = dict(truth)
    far[(1, 2)], far[(6, 6)] = truth[(6, 6)], truth[(1, 2)]
    assert repair_by_swaps(far, _TableCost(true, 1.5), frame, reach=2) == (truth, 1)
    assert repair_by_swaps(far, _TableCost(true, 1.5), frame, reach=2, far_count=0) == (far, 0)
    assert repair_by_swaps(far, _TableCost(true, 1.5), frame) == (far, 0)


def test_blocks_of_pieces_are_swapped_back_and_the_piece_between_turned():
    """Two pairs of pieces, each a frame piece and the interior piece above it, in each other's place, and the
    interior piece between them turned half round (as a 10 x 10 template puzzle came out): one block swap, with
    the pieces round the blocks turned their best way, puts the grid right."""
    from jigsolve.assemble.interior import block_swaps, repair_by_swaps

    truth, true = _upright_grid(5, 6)
    frame = {cell for cell, _ in frame_cell_sequence(5, 6)}
    bad = dict(truth)
    for x, y in (((3, 1), (3, 3)), ((4, 1), (4, 3))):
        bad[x], bad[y] = truth[y], truth[x]
    bad[(3, 2)] = (truth[(3, 2)][0], 2)
    cells = dict(bad)
    assert block_swaps(cells, _TableCost(true, 5.0), reach=2, most=20) == 1 and cells == truth
    assert block_swaps(cells, _TableCost(true, 5.0), reach=2, most=20) == 0
    assert repair_by_swaps(bad, _TableCost(true, 5.0), frame, reach=0)[0] != truth


def test_block_swaps_trade_frame_cells_only_with_frame_cells():
    """A block swap trades each cell of one block with the same cell of the other. Here the grid is put right by
    trading a frame cell with an interior one (a frame piece moved inside mates nothing with its flat side; an
    8 x 13 `--similar` puzzle came out so): given the frame cells, that swap is not made, as in the pair swaps."""
    from jigsolve.assemble.interior import block_swaps

    truth, true = _upright_grid(5, 6)
    frame = frame_positions(5, 6)
    bad = dict(truth)
    for x, y in (((0, 2), (1, 4)), ((1, 2), (2, 4))):
        bad[x], bad[y] = truth[y], truth[x]
    cells = dict(bad)
    assert block_swaps(cells, _TableCost(true, 5.0), reach=2, most=20) == 1 and cells == truth
    cells = dict(bad)
    block_swaps(cells, _TableCost(true, 5.0), reach=2, most=20, frame_cells=frame)
    assert {cells[c][0] for c in frame} == {bad[c][0] for c in frame}


def test_a_swap_gain_is_what_the_total_cost_drops():
    """Two cells side by side share a mating: the gain counts it once, as the total cost does."""
    from jigsolve.assemble.interior import _swap_gain, total_cost

    truth, true = _upright_grid(3, 4)
    cost = _TableCost(true, 2.0)
    for a, b in (((1, 1), (1, 2)), ((0, 1), (2, 2)), ((1, 0), (1, 2))):
        gain, na, nb = _swap_gain(truth, cost, a, b)
        swapped = {**truth, a: na, b: nb}
        assert gain == pytest.approx(total_cost(truth, cost) - total_cost(swapped, cost))
        assert gain < 0


def test_a_piece_put_in_by_elimination_is_swapped_home_and_checked_there():
    """In a 6 x 6 the beam put piece 15 in cell (2, 2) and left (2, 3) empty: elimination puts piece 14 there,
    the swap repair then puts both home, and the eliminated piece is checked and named at its final cell,
    (2, 2), where it fits."""
    from jigsolve.assemble.solve import AssemblyState, elimination_stage

    truth, true = _upright_grid(6, 6)
    st = AssemblyState([], AssemblyConfig(), (), None)
    st.rows, st.cols, st.cost = 6, 6, _TableCost(true, 5.0)
    st.frame_cells = {cell: truth[cell] for cell, _ in frame_cell_sequence(6, 6)}
    st.frame_ids = [pid for pid, _ in st.frame_cells.values()]
    st.interior = [pid for cell, (pid, _) in truth.items() if cell not in st.frame_cells]
    st.cells = {cell: v for cell, v in truth.items() if cell != (2, 3)}
    st.cells[(2, 2)] = truth[(2, 3)]
    elimination_stage(st)
    assert st.cells == truth and not st.doubtful and not st.unplaced
    assert any("swap repair made 1 move" in m for m in st.messages)
    assert "piece 14 put in the last free cell (2, 2) by elimination" in st.messages, st.messages


class _PairTable:
    """A stand-in for PairCost: each pair of sides in ``table`` costs its value, any other ``wrong``."""

    def __init__(self, table: dict, wrong: float = 5.0):
        self.table, self.wrong, self.median_best = {frozenset(k): v for k, v in table.items()}, wrong, 1.0

    def __call__(self, a, b):
        return self.table.get(frozenset((a, b)), self.wrong)


def test_elimination_puts_frame_pieces_in_frame_cells_while_it_can():
    """A frame cell and an interior cell are empty, a frame piece and an interior piece left. The interior piece
    fits the frame cell cheapest (its side turned outward faces nothing, as 8 x 13 `--similar` coffee on black
    seed 2 came out), so taken cheapest first it goes there and the frame piece inside; told which cells and
    pieces are the frame's, each goes to its own kind of cell."""
    from jigsolve.assemble.sides import BOTTOM, LEFT, RIGHT, TOP, facing
    from jigsolve.assemble.solve import eliminate

    grid = {(r, c): (3 * r + c, 0) for r in range(3) for c in range(3)}
    side = {d: facing(0, d) for d in (TOP, BOTTOM, LEFT, RIGHT)}
    cost = _PairTable({((1, side[LEFT]), (0, side[RIGHT])): 1.0, ((1, side[RIGHT]), (2, side[LEFT])): 1.0,
                       ((4, side[LEFT]), (0, side[RIGHT])): 0.5, ((4, side[RIGHT]), (2, side[LEFT])): 0.5,
                       ((4, side[LEFT]), (3, side[RIGHT])): 1.0, ((4, side[RIGHT]), (5, side[LEFT])): 1.0,
                       ((4, side[BOTTOM]), (7, side[TOP])): 1.0})
    frame = frame_positions(3, 3)

    def placed(*kinds):
        cells = {cell: v for cell, v in grid.items() if cell not in ((0, 1), (1, 1))}
        return [(cell, pid) for cell, pid, _ in eliminate(cells, [(0, 1), (1, 1)], [1, 4], cost, *kinds)]

    assert placed() == [((0, 1), 4), ((1, 1), 1)]
    assert placed(frame, {p for p in range(9) if p != 4}) == [((0, 1), 1), ((1, 1), 4)]


def test_a_capped_cost_counts_a_mating_that_cannot_be_as_dear_only():
    """The near and block swaps weigh matings capped at ``doubt`` median best scores: a piece whose sides vision
    misread (its matings at home "almost infinity") is not pulled away by the matings that cannot be."""
    from jigsolve.assemble.interior import CappedCost

    cost = _TableCost({((1, 0), (2, 2))}, BIG)
    capped = CappedCost.of(cost, 3.0 * cost.median_best)
    assert capped((1, 0), (2, 2)) == 1.0 and capped((1, 0), (3, 2)) == 3.0
    assert capped.median_best == 1.0 and capped.true is cost.true
