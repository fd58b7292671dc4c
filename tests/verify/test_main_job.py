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
