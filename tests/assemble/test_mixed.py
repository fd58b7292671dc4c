"""Several puzzles mixed in one input: the frames found together, each puzzle solved in its own grid."""

import numpy as np
import pytest

from jigsolve.assemble import AssemblyConfig, PuzzleCountError, assemble
from jigsolve.assemble.frame import cover_by_cycles
from jigsolve.score import score
from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
from jigsolve.vision import collect_inputs, extract_pieces


def _planted_cycles(sizes, seed=0):
    """Arc costs with one cheap cycle through each group of nodes (0.01 an arc), the rest dear."""
    rng = np.random.default_rng(seed)
    n = sum(sizes)
    M = rng.uniform(0.5, 1.0, (n, n))
    perm, start, cycles = rng.permutation(n), 0, []
    for size in sizes:
        cyc = [int(v) for v in perm[start:start + size]]
        for k in range(size):
            M[cyc[k], cyc[(k + 1) % size]] = 0.01
        cycles.append(cyc)
        start += size
    return M, cycles


def _same_cycle(a, b):
    k = a.index(b[0]) if b[0] in a else -1
    return k >= 0 and a[k:] + a[:k] == b


def test_cover_by_cycles_finds_the_planted_cycles_and_obeys_the_cuts():
    M, cycles = _planted_cycles([4, 5, 3])
    found, alone = cover_by_cycles(M, lambda c: None)
    assert alone == [] and len(found) == 3
    assert all(any(_same_cycle(f, c) for f in found) for c in cycles)
    # Cycles of three forbidden: the three nodes are left out (cheaper than joining them to another cycle).
    found, alone = cover_by_cycles(M, lambda c: "set" if len(c) == 3 else None, leave=0.05)
    assert sorted(alone) == sorted(cycles[2]) and len(found) == 2
    # Without leaving out, they must join another cycle: every node covered, no cycle of three.
    found, alone = cover_by_cycles(M, lambda c: "set" if len(c) == 3 else None)
    assert alone == [] and sum(map(len, found)) == 12 and all(len(f) != 3 for f in found)


@pytest.fixture(scope="module")
def two_puzzles(tmp_path_factory):
    """A 3 x 4 and a 4 x 5 puzzle mixed on the same scans, read back by the vision stage."""
    folder = tmp_path_factory.mktemp("mixed")
    synth = make_synth(SynthConfig(grids=((3, 4), (4, 5)), scan=ScanConfig(px=120, per_sheet=16), seed=3))
    synth.write(folder)
    return synth, folder, list(extract_pieces(collect_inputs([str(folder)])[0]).solution.pieces)


def test_two_mixed_puzzles_come_out_as_two_perfect_puzzles(two_puzzles):
    synth, folder, pieces = two_puzzles
    assert len(pieces) == 32
    asm = assemble(pieces)
    sol = asm.solution
    assert asm.complete, asm.messages
    assert sorted((pz.rows, pz.cols) for pz in sol.puzzles) == [(3, 4), (4, 5)]
    assert [m["complete"] for m in sol.stats["assembly"]["puzzles"]] == [True, True]
    assert len(sol.stats["assembly"]["confidence"]) == 2
    assert score(sol, synth.truth, truth_dir=folder).perfect
    assert len(asm.grids) == 2 and asm.cells == asm.grids[0]


def test_a_number_of_puzzles_that_the_frames_do_not_fit_is_refused(two_puzzles):
    _, _, pieces = two_puzzles
    with pytest.raises(PuzzleCountError, match="3 puzzles asked for.*close 2 frames"):
        assemble(pieces, AssemblyConfig(puzzles=3))
    asm = assemble(pieces, AssemblyConfig(puzzles=2))
    assert asm.complete and len(asm.solution.puzzles) == 2


def test_one_puzzle_asked_for_is_one_grid_as_before(two_puzzles):
    _, _, pieces = two_puzzles
    asm = assemble(pieces, AssemblyConfig(puzzles=1))
    assert not asm.complete
    assert "puzzles" not in asm.solution.stats["assembly"]


def test_generator_mixes_grids_of_different_sizes():
    synth = make_synth(SynthConfig(cut=CutConfig(2, 2), grids=((2, 3), (3, 3)), scan=ScanConfig(px=60), seed=1))
    assert [(pz.rows, pz.cols, len(pz.placements)) for pz in synth.truth.puzzles] == [(2, 3, 6), (3, 3, 9)]
    assert synth.config.puzzles == 2 and len(synth.truth.pieces) == 15


@pytest.mark.slow
def test_a_puzzle_short_of_frame_pieces_is_filled_in_the_grid_asked_for(two_puzzles):
    from jigsolve.score import match_pieces
    from jigsolve.model import Solution

    synth, folder, pieces = two_puzzles
    to_truth = match_pieces(Solution((), tuple(pieces)), synth.truth, truth_dir=folder)
    big = {pl.piece for pl in synth.truth.puzzles[1].placements}   # the 4 x 5
    edges = [p.id for p in pieces if to_truth[p.id] in big and p.kind == "edge"][:2]
    present = [p for p in pieces if p.id not in edges]
    asm = assemble(present, AssemblyConfig(grids=((3, 4), (4, 5))))
    sol = asm.solution
    assert [(pz.rows, pz.cols, len(pz.placements)) for pz in sol.puzzles] == [(3, 4, 12), (4, 5, 18)]
    assert [m["complete"] for m in sol.stats["assembly"]["puzzles"]] == [True, False]
    sc = score(sol, synth.truth, truth_dir=folder)
    assert sorted(p.correct_cells for p in sc.puzzles) == [12, 18], sc.as_dict()


def test_a_grid_asked_for_that_no_pieces_fill_is_said_and_not_complete(two_puzzles):
    _, _, pieces = two_puzzles
    asm = assemble(pieces, AssemblyConfig(grids=((3, 4), (4, 5), (2, 6))))
    assert sorted((pz.rows, pz.cols) for pz in asm.solution.puzzles) == [(3, 4), (4, 5)]
    assert not asm.complete
    assert any("no pieces are left for the 2 x 6 grid" in m for m in asm.messages)
