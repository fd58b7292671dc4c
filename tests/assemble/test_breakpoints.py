import pytest
import numpy as np

from jigsolve.assemble import AssemblyConfig, assemble
from jigsolve.assemble.breakpoints import BreakpointRepairConfig, repair_breakpoints
from jigsolve.match import all_pairs
from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
from jigsolve.vision import collect_inputs, extract_pieces
from jigsolve.vision.pipeline import other_breakpoints


def _pieces(tmp_path):
    synth = make_synth(SynthConfig(cut=CutConfig(4, 5), scan=ScanConfig(px=150, per_sheet=20), seed=6))
    synth.write(tmp_path)
    return synth, list(extract_pieces(collect_inputs([str(tmp_path)])[0]).solution.pieces)


@pytest.mark.slow
def test_wrong_breakpoints_are_mended_by_matching(tmp_path):
    synth, pieces = _pieces(tmp_path)
    assert repair_breakpoints(pieces, all_pairs(pieces)) == (pieces, [])   # right corners: nothing to mend
    # Give an interior piece wrong corners: a next-best choice that keeps its four sides tabs and blanks.
    victim = next(p for p in pieces if p.kind == "interior")
    wrong = next(a for a in other_breakpoints(victim)
                 if all(s.kind != "flat" for s in a.sides)
                 and np.abs(np.sort(a.corners, axis=0) - np.sort(victim.corners, axis=0)).max() > 10)
    broken = [wrong if p.id == victim.id else p for p in pieces]
    mended, log = repair_breakpoints(broken, all_pairs(broken))
    assert [r["piece"] for r in log] == [victim.id] and log[0]["after"] < log[0]["before"]
    fixed = next(p for p in mended if p.id == victim.id)
    np.testing.assert_allclose(np.sort(fixed.corners, axis=0), np.sort(victim.corners, axis=0), atol=3.0)
    assert all(s.colours is not None for s in fixed.sides)      # the picture along the sides carried over
    # the solver mends it on its own: a complete solution; switched off, the wrong sides cannot mate
    from jigsolve.score import score

    asm = assemble(broken, AssemblyConfig())
    assert asm.solution.stats["assembly"]["breakpoints_repaired"][0]["piece"] == victim.id
    assert asm.complete and score(asm.solution, synth.truth, truth_dir=tmp_path).perfect
    off = assemble(broken, AssemblyConfig(breakpoints=BreakpointRepairConfig(enabled=False)))
    assert not off.complete and off.solution.stats["assembly"]["impossible_matings"] > 0
