"""The verification loop of Fig. 1 in the main job: jigsolve.solve(verify=...) and solve --verify."""

import json

import pytest

from jigsolve import api
from jigsolve.cli import main
from jigsolve.model import read_solution
from jigsolve.score import score
from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
from jigsolve.verify import AskVerifier, Mating, Verdict


@pytest.fixture(scope="module")
def similar(tmp_path_factory):
    """A 4 x 5 puzzle of nearly identical tabs, written: (folder, truth file)."""
    folder = tmp_path_factory.mktemp("similar")
    make_synth(SynthConfig(cut=CutConfig(4, 5, similar=True), scan=ScanConfig(px=120, per_sheet=20), seed=4)
               ).write(folder)
    return folder, folder / "ground_truth.json"


def test_the_loop_with_the_oracle_ends_with_every_mating_verified(similar):
    folder, truth = similar
    res = api.solve([str(folder)], verify=api.make_verifier(f"truth:{truth}"))
    rounds = res.solution.stats["verification"]
    assert rounds and rounds[-1]["all_correct"]
    assert sum(r["verified"] for r in rounds) >= rounds[-1]["matings"] == 31
    assert all(c["verdict"] in ("correct", "incorrect") for r in rounds for c in r["checked"])
    assert rounds[0]["changed"] == 20
    assert score(res.solution, read_solution(truth), truth_dir=folder).perfect


def test_a_person_answers_from_an_image_of_each_mating(similar, tmp_path):
    folder, _ = similar
    asked = []
    res = api.solve([str(folder)], rounds=1, verify=lambda pieces: AskVerifier(
        {p.id: p.outline for p in pieces}, tmp_path, ask=lambda q: asked.append(q) or "y"))
    assert len(asked) == res.solution.stats["verification"][0]["verified"] == 31
    assert len(list(tmp_path.glob("mating_*.png"))) == 31
    v = AskVerifier({}, tmp_path, ask=lambda q: "y")
    assert v.verify(Mating(1, 2, 0, 2, None, None)) == Verdict.UNDECIDABLE   # pieces it has no outline of


def test_bad_verifiers_are_one_line_each(similar, tmp_path, capsys):
    folder, _ = similar
    other = tmp_path / "other"
    make_synth(SynthConfig(cut=CutConfig(3, 3), scan=ScanConfig(px=100), seed=1)).write(other)
    cases = [(["--verify", f"truth:{other / 'ground_truth.json'}"], "the truth of other scans"),
             (["--verify", "truth:" + str(tmp_path / "none.json")], "no such file"),
             (["--verify", "bogus"], "unknown verifier 'bogus'"),
             (["--puzzles", "0"], "--puzzles must be between 1 and 100")]
    for extra, words in cases:
        assert main(["solve", str(folder), "--out", str(tmp_path / "out"), "--quiet", "--force", *extra]) == 2
        err = capsys.readouterr().err
        assert words in err and "Traceback" not in err


def test_solve_verify_writes_the_rounds_into_solution_and_report(similar, tmp_path, capsys):
    folder, truth = similar
    out = tmp_path / "out"
    assert main(["solve", str(folder), "--out", str(out), "--quiet", "--verify", f"truth:{truth}"]) == 0
    assert "verification round 1:" in capsys.readouterr().out
    data = json.loads((out / "solution.json").read_text())
    assert data["stats"]["verification"][-1]["all_correct"]
    assert "Verification rounds" in (out / "report.html").read_text()


class _FitsEachAlone:
    """A group verifier on the oracle that, like the robot on alike shapes, finds every pair fitting alone and
    only the piece between all its neighbours at once wrong."""

    def __init__(self, oracle):
        self.oracle, self.groups = oracle, []

    def verify(self, mating):
        return Verdict.CORRECT

    def verify_group(self, matings):
        self.groups.append([m.fixed for m in matings])
        right = all(self.oracle.verify(m) == Verdict.CORRECT for m in matings)
        return [Verdict.CORRECT if right else Verdict.UNDECIDABLE] * len(matings), right


def test_a_piece_that_fits_each_neighbour_but_not_all_is_left_undecided_and_dearer(similar):
    from jigsolve.assemble import assemble
    from jigsolve.assemble.sides import PairCost
    from jigsolve.match import all_pairs
    from jigsolve.verify import LoopConfig, oracle_from_truth
    from jigsolve.verify.loop import _verify_round
    from jigsolve.vision import collect_inputs, extract_pieces

    folder, truth = similar
    pieces = list(extract_pieces(collect_inputs([str(folder)])[0]).solution.pieces)
    cost = PairCost(pieces, all_pairs(pieces))
    asm = assemble(pieces)
    cells = dict(asm.cells)
    cells[(1, 1)], cells[(2, 3)] = cells[(2, 3)], cells[(1, 1)]   # two interior pieces swapped
    fake = _FitsEachAlone(oracle_from_truth(pieces, read_solution(truth), truth_dir=folder))
    before = {k: cost(a, b) for a, b, _ in _matings(cells) for k in [(a, b)]}
    verdicts: dict = {}
    rnd = _verify_round(1, asm, [cells], fake, cost, LoopConfig(), verdicts, None)
    assert len(fake.groups) == 19 and max(map(len, fake.groups)) == 2   # each piece but the first, at once
    assert not rnd.all_correct and rnd.incorrect == 0 and rnd.undecidable >= 4
    undecided = [k for k, v in verdicts.items() if v == Verdict.UNDECIDABLE]
    from jigsolve.assemble.sides import BIG
    dearer = [min(BIG / 2, 3 * before[k] if k in before else 3 * before[k[::-1]]) for k in undecided]
    assert [cost(*k) for k in undecided] == pytest.approx(dearer)


def _matings(cells):
    from jigsolve.verify import solution_matings
    return solution_matings(cells)
