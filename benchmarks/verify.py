"""Verification loop benchmark (Fig. 1): `--similar` puzzles, which shape matching alone gets wrong.

    .venv/bin/python benchmarks/verify.py [--seeds 3] [--rounds 8] [--robot-seeds 1 --robot-rounds 3]
                                          [--chain-seeds 0 --chain-rounds 3]
                                          [--robot-clearance 0.3] [--solver plain|full]

``--solver plain`` (default) is the paper's solver, each mating scored alone (no loop closure, no
whole-grid fill), which gets these puzzles wrong, so the loop has something to mend; ``full`` is
jigsolve's default, which solves them without help (then the first round is already all correct).

The oracle verifier answers from the ground truth (it measures the loop itself); the robot verifier
simulates every mating with the true piece shapes and decides from its sensors; the closed-chain robot
verifier (``chain``) puts each piece in between all its placed neighbours at once, as the paper's
four-piece assembly does.  Ends with one JSON line.
"""

from __future__ import annotations

import argparse
import json
import shutil
import time
from dataclasses import replace
from pathlib import Path

from jigsolve.assemble import AssemblyConfig
from jigsolve.assemble.interior import BeamConfig
from jigsolve.robot.controllers import TransitionConfig
from jigsolve.robot.experiments import SweepConfig
from jigsolve.robot.scene import SceneConfig
from jigsolve.score import match_pieces, score
from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
from jigsolve.robot.verifier import ClosedChainVerifier, RobotVerifier
from jigsolve.verify import LoopConfig, OracleVerifier, verification_loop
from jigsolve.vision import collect_inputs, extract_pieces

OUT = Path(__file__).resolve().parents[1] / "bench-out" / "verify"


SOLVERS = {"plain": AssemblyConfig(beam=BeamConfig(loop_weight=0.0), whole_grid_kbest=0), "full": AssemblyConfig()}


def run(seed: int, kind: str, rounds: int, clearance_mm: float = 0.3, solver: str = "plain") -> dict:
    out = OUT / f"similar_{seed}"
    shutil.rmtree(out, ignore_errors=True)
    synth = make_synth(SynthConfig(cut=CutConfig(8, 13, similar=True), scan=ScanConfig(per_sheet=30), seed=seed))
    synth.write(out, workers=2)
    res = extract_pieces(collect_inputs([str(out)])[0], workers=2)
    to_truth = match_pieces(res.solution, synth.truth, truth_dir=out)
    if kind == "oracle":
        verifier = OracleVerifier(synth.truth, to_truth)
    else:
        shapes = {p.id: p for p in synth.truth.pieces}
        # A tighter clearance needs finer lateral steps in the transition moves (half the clearance).
        cfg = SweepConfig(scene=replace(SceneConfig(), clearance_mm=clearance_mm),
                          transition=replace(TransitionConfig(), lateral_step_mm=min(0.1, clearance_mm / 2)))
        kind_of = ClosedChainVerifier if kind == "chain" else RobotVerifier
        verifier = kind_of({s: shapes[t].outline for s, t in to_truth.items()}, cfg,
                           error_mm=min(0.2, clearance_mm), error_deg=min(0.5, 2 * clearance_mm))
    t0 = time.perf_counter()
    loop = verification_loop(res.solution.pieces, verifier, SOLVERS[solver], loop=LoopConfig(max_rounds=rounds),
                             workers=2)
    secs = time.perf_counter() - t0
    first = loop.rounds[0]
    final = score(loop.assembly.solution, synth.truth, truth_dir=out)
    return {"seed": seed, "verifier": kind, "solver": solver, "clearance_mm": clearance_mm if kind == "robot" else None,
            "rounds": len(loop.rounds), "verifications": verifier.calls,
            "first_round_judged_correct": f"{first.correct}/{first.matings}",
            "final_neighbour_accuracy": round(final.neighbour_accuracy, 4), "final_perfect": final.perfect,
            "accuracy_per_round": [round(score(sol, synth.truth, truth_dir=out).neighbour_accuracy, 4)
                                   for sol in loop.solutions],
            "seconds_per_verification": round(secs / max(1, verifier.calls), 2),
            "per_round": [{k: v for k, v in r.__dict__.items() if k != "checked"} for r in loop.rounds],
            "seconds": round(secs, 1)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--robot-seeds", type=int, default=1)
    ap.add_argument("--robot-rounds", type=int, default=3)
    ap.add_argument("--chain-seeds", type=int, default=0, help="seeds with the closed-chain robot verifier")
    ap.add_argument("--chain-rounds", type=int, default=3)
    ap.add_argument("--robot-clearance", type=float, default=0.3, help="mm between mating sides in the simulation")
    ap.add_argument("--solver", choices=sorted(SOLVERS), default="plain",
                    help="plain: the paper's pair scores only (default); full: jigsolve's default solver")
    args = ap.parse_args()
    runs = []
    for kind, n, rounds in (("oracle", args.seeds, args.rounds), ("robot", args.robot_seeds, args.robot_rounds),
                            ("chain", args.chain_seeds, args.chain_rounds)):
        for seed in range(n):
            r = run(seed, kind, rounds, args.robot_clearance, args.solver)
            runs.append(r)
            judged = r["first_round_judged_correct"]
            print(f"similar 8 x 13 seed {seed}, {kind}: first solution: {judged} matings judged correct by the "
                  f"verifier; after {r['rounds']} rounds ({r['verifications']} verifications, {r['seconds']} s) "
                  f"neighbour accuracy {r['final_neighbour_accuracy']}", flush=True)
    print(json.dumps({"benchmark": "verify", "runs": runs}))


if __name__ == "__main__":
    main()
