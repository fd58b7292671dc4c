import numpy as np
import pytest

from jigsolve.assemble import AssemblyConfig
from jigsolve.assemble.interior import BeamConfig
from jigsolve.assemble.sides import BIG, PairCost
from jigsolve.match import all_pairs
from jigsolve.score import match_pieces, score
from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
from jigsolve.verify import LoopConfig, Mating, OracleVerifier, Verdict, solution_matings, verification_loop
from jigsolve.vision import collect_inputs, extract_pieces


@pytest.fixture(scope="module")
def similar_set(tmp_path_factory):
    # Nearly identical tabs: shape matching alone gets most of this wrong (the paper's hard case).
    d = tmp_path_factory.mktemp("similar")
    synth = make_synth(SynthConfig(cut=CutConfig(5, 6, similar=True), scan=ScanConfig(px=150, per_sheet=30), seed=3))
    synth.write(d)
    res = extract_pieces(collect_inputs([str(d)])[0])
    return synth, res, d


def test_feedback_sets_the_score_matrix_as_the_paper_says(similar_set):
    synth, res, d = similar_set
    pieces = list(res.solution.pieces)
    cost = PairCost(pieces, all_pairs(pieces))
    tab = next(iter(cost.index))                   # some (piece, side) that is not flat
    others = [k for k in cost.index if k[0] != tab[0]]
    a, b = others[0], others[1]
    cost.reject(tab, a)
    assert cost(tab, a) == BIG and cost(a, tab) == BIG
    before = cost(tab, b)
    cost.confirm(tab, b)
    assert cost(tab, b) == 0.0 and before >= 0
    # the rest of the row and column: every other mating of either side is "almost infinity"
    assert all(cost(tab, k) == BIG for k in others[2:12]) and all(cost(b, k) == BIG for k in others[2:12] if k != tab)


def test_loop_with_an_oracle_mends_a_wrong_solution(similar_set):
    synth, res, d = similar_set
    pieces = list(res.solution.pieces)
    oracle = OracleVerifier(synth.truth, match_pieces(res.solution, synth.truth, truth_dir=d))
    # The paper's solver, pair scores only (no loop closure, no whole-grid fill, which solve this set alone)
    plain = AssemblyConfig(beam=BeamConfig(loop_weight=0.0), whole_grid_kbest=0)
    out = verification_loop(pieces, oracle, plain, loop=LoopConfig(max_rounds=8))
    first = out.rounds[0]
    assert first.incorrect > 0                       # shape alone was wrong here
    final = score(out.assembly.solution, synth.truth, truth_dir=d)
    # with a verifier that is right, the loop ends with every mating verified correct: the true solution
    assert out.rounds[-1].all_correct and final.perfect, [r.__dict__ for r in out.rounds]
    # every verdict went into the scores: no mating is verified twice
    assert sum(r.verified for r in out.rounds) == len(out.verdicts) == oracle.calls


def test_oracle_judges_pose_not_just_adjacency(similar_set):
    synth, res, d = similar_set
    to_truth = match_pieces(res.solution, synth.truth, truth_dir=d)
    oracle = OracleVerifier(synth.truth, to_truth)
    back = {t: s for s, t in to_truth.items()}
    pl = {p.piece: p for p in synth.truth.puzzles[0].placements}
    at = {(p.row, p.col): p.piece for p in pl.values()}
    a, b = at[(1, 1)], at[(1, 2)]
    # the truth's own poses: correct; the same pair with b turned by 90 degrees: incorrect; non-neighbours: incorrect
    good = Mating(back[a], back[b], 0, 0, pl[a].transform, pl[b].transform)
    assert oracle.verify(good) == Verdict.CORRECT
    R = np.array([[0, -1.0], [1, 0]])
    turned = np.hstack([R @ pl[b].transform[:, :2], pl[b].transform[:, 2:]])
    assert oracle.verify(Mating(back[a], back[b], 0, 0, pl[a].transform, turned)) == Verdict.INCORRECT
    far = at[(3, 4)]
    assert oracle.verify(Mating(back[a], back[far], 0, 0, pl[a].transform, pl[far].transform)) == Verdict.INCORRECT


def test_solution_matings_lists_each_adjacency_once():
    cells = {(0, 0): (1, 0), (0, 1): (2, 0), (1, 0): (3, 0), (1, 1): (4, 0)}
    m = solution_matings(cells)
    assert len(m) == 4 and {x[0][0] for x in m} == {1, 2, 3}
