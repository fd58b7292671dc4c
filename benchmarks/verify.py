"""Verification loop benchmark (Fig. 1): `--similar` puzzles, which shape matching alone gets wrong.

    .venv/bin/python benchmarks/verify.py [--seeds 3] [--rounds 8] [--robot-seeds 1 --robot-rounds 3]
                                          [--chain-seeds 0 --chain-rounds 3 --chain-from 0]
                                          [--robot-clearance 0.3] [--solver plain|full] [--geometry 0]

``--solver plain`` (default) is the paper's solver, each mating scored alone (no loop closure, no
whole-grid fill), which gets these puzzles wrong, so the loop has something to mend; ``full`` is
jigsolve's default, which solves them without help (then the first round is already all correct).

The oracle verifier answers from the ground truth (it measures the loop itself); the robot verifier
simulates every mating with the true piece shapes and decides from its sensors; the closed-chain robot
verifier (``chain``) puts each piece in between all its placed neighbours at once, as the paper's
four-piece assembly does.  ``--geometry N`` tests, without simulating, whether each piece of the plain
solver's first solution fits (its true shape, at the solution's pose, within a small shift and turn) beside
each placed neighbour and between all of them: what no force-sensing verifier can see past.
Ends with one JSON line.
"""

from __future__ import annotations

import argparse
import json
import shutil
import time
from dataclasses import replace
from pathlib import Path

from jigsolve.assemble import AssemblyConfig, assemble
from jigsolve.assemble.interior import BeamConfig
from jigsolve.robot.controllers import TransitionConfig
from jigsolve.robot.experiments import SweepConfig
from jigsolve.robot.scene import SceneConfig
from jigsolve.score import match_pieces, score
from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
from jigsolve.robot.verifier import ClosedChainVerifier, RobotVerifier
from jigsolve.verify import LoopConfig, Mating, OracleVerifier, Verdict, verification_loop
from jigsolve.vision import collect_inputs, extract_pieces

OUT = Path(__file__).resolve().parents[1] / "bench-out" / "verify"


SOLVERS = {"plain": AssemblyConfig(beam=BeamConfig(loop_weight=0.0), whole_grid_kbest=0), "full": AssemblyConfig()}


def _similar_set(seed: int, name: str = "similar"):
    """A `--similar` 8 x 13 set, its pieces as vision finds them, and the map of their ids to the truth's."""
    out = OUT / f"{name}_{seed}"
    shutil.rmtree(out, ignore_errors=True)
    synth = make_synth(SynthConfig(cut=CutConfig(8, 13, similar=True), scan=ScanConfig(per_sheet=30), seed=seed))
    synth.write(out, workers=2)
    res = extract_pieces(collect_inputs([str(out)])[0], workers=2)
    return out, synth, res, match_pieces(res.solution, synth.truth, truth_dir=out)


def _robot(synth, to_truth: dict, kind: str, clearance_mm: float):
    """The simulated robot verifier (``kind`` "robot": pair by pair; "chain": between all neighbours) with the
    true shapes of the solution's pieces."""
    shapes = {p.id: p for p in synth.truth.pieces}
    # A tighter clearance needs finer lateral steps in the transition moves (half the clearance).
    cfg = SweepConfig(scene=replace(SceneConfig(), clearance_mm=clearance_mm),
                      transition=replace(TransitionConfig(), lateral_step_mm=min(0.1, clearance_mm / 2)))
    kind_of = ClosedChainVerifier if kind == "chain" else RobotVerifier
    return kind_of({s: shapes[t].outline for s, t in to_truth.items()}, cfg, error_mm=min(0.2, clearance_mm),
                   error_deg=min(0.5, 2 * clearance_mm))


def _fits(fixed: list, moving, clearance_mm: float, search_mm: float, search_deg: float) -> bool:
    """Whether the moving piece, turned and shifted within the search, overlaps none of the fixed ones (all
    shrunk by half the clearance, as in the robot's scene): then no rigid motion's forces can tell it out."""
    import numpy as np
    import shapely
    from shapely import affinity
    from shapely.geometry import Polygon

    grow = -clearance_mm / 2
    walls = shapely.union_all([Polygon(f).buffer(grow, join_style="mitre") for f in fixed])
    piece = Polygon(moving).buffer(grow, join_style="mitre")
    steps = np.arange(-search_mm, search_mm + 1e-9, 0.05)
    shifts = sorted(((x, y) for x in steps for y in steps if x * x + y * y <= search_mm ** 2),
                    key=lambda v: v[0] ** 2 + v[1] ** 2)
    for yaw in sorted(np.arange(-search_deg, search_deg + 1e-9, 0.25), key=abs):
        turned = affinity.rotate(piece, yaw, origin="centroid")
        if any(shapely.intersection(walls, affinity.translate(turned, x, y)).area <= 1e-4 for x, y in shifts):
            return True
    return False


def geometry(seed: int, clearance_mm: float = 0.3, search_mm: float = 0.3, search_deg: float = 0.5,
             robot: int = 0) -> dict:
    """The plain solver's first solution of a `--similar` set: for each piece with its placed left and upper
    neighbours, whether it is right (the truth) and whether its true shape fits between them where the
    solution puts it (some small shift and turn leaves no overlap): the limit of any force-sensing verifier.
    With ``robot`` > 0, up to that many pieces of each class are also put between their neighbours (at their
    planned poses) by the closed-chain robot verifier, and its verdicts counted."""
    out, synth, res, to_truth = _similar_set(seed, "geometry")
    asm = assemble(list(res.solution.pieces), SOLVERS["plain"], workers=2)
    oracle = OracleVerifier(synth.truth, to_truth)
    shapes = {p.id: p.outline for p in synth.truth.pieces}
    pz = asm.solution.puzzles[0]
    at = {(pl.row, pl.col): pl for pl in pz.placements}
    mm = LoopConfig().cell_mm / float(asm.solution.stats["assembly"]["pitch_px"])

    def placed(pl):
        pts = shapes[to_truth[pl.piece]]
        return (pts @ pl.transform[:, :2].T + pl.transform[:, 2]) * mm
    table = {(w, f): 0 for w in ("right", "wrong") for f in ("fits_all", "fits_each_not_all", "fits_none")}
    robot_verdicts: dict = {}
    for (r, c), pl in at.items():
        nbs = [at[cell] for cell in ((r, c - 1), (r - 1, c)) if cell in at]
        if not nbs or pl.piece not in to_truth or any(nb.piece not in to_truth for nb in nbs):
            continue
        right = all(oracle.verify(Mating(nb.piece, pl.piece, 0, 0, nb.transform, pl.transform, mm))
                    == Verdict.CORRECT for nb in nbs)
        each = all(_fits([placed(nb)], placed(pl), clearance_mm, search_mm, search_deg) for nb in nbs)
        both = each and _fits([placed(nb) for nb in nbs], placed(pl), clearance_mm, search_mm, search_deg)
        key = ("right" if right else "wrong", "fits_all" if both else "fits_each_not_all" if each else "fits_none")
        table[key] += 1
        if table[key] <= robot:   # the robot's verdict, a fresh table: the neighbours where the solution puts them
            found, together = _robot(synth, to_truth, "chain", clearance_mm).verify_group(
                [Mating(nb.piece, pl.piece, 0, 0, nb.transform, pl.transform, mm) for nb in nbs])
            tally = robot_verdicts.setdefault(" ".join(key), {})
            name = "in between all" if together else "/".join(sorted({v.value for v in found}))
            tally[name] = tally.get(name, 0) + 1
    return {"seed": seed, "clearance_mm": clearance_mm, "search_mm": search_mm, "search_deg": search_deg,
            "neighbour_accuracy": round(score(asm.solution, synth.truth, truth_dir=out).neighbour_accuracy, 4),
            "pieces": {f"{w} {f}": n for (w, f), n in table.items()}, "robot": robot_verdicts}


def run(seed: int, kind: str, rounds: int, clearance_mm: float = 0.3, solver: str = "plain") -> dict:
    out, synth, res, to_truth = _similar_set(seed)
    verifier = OracleVerifier(synth.truth, to_truth) if kind == "oracle" else _robot(synth, to_truth, kind,
                                                                                     clearance_mm)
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
    ap.add_argument("--chain-from", type=int, default=0, help="the first seed of the closed-chain runs")
    ap.add_argument("--robot-clearance", type=float, default=0.3, help="mm between mating sides in the simulation")
    ap.add_argument("--solver", choices=sorted(SOLVERS), default="plain",
                    help="plain: the paper's pair scores only (default); full: jigsolve's default solver")
    ap.add_argument("--geometry", type=int, default=0,
                    help="seeds whose first solution is tested for what fits where (no simulation)")
    ap.add_argument("--geometry-robot", type=int, default=0,
                    help="with --geometry: up to this many pieces of each class put in by the closed-chain robot")
    args = ap.parse_args()
    runs = []
    for seed in range(args.geometry):
        runs.append(geometry(seed, args.robot_clearance, robot=args.geometry_robot))
        print(f"similar 8 x 13 seed {seed}, geometry: {runs[-1]['pieces']}", flush=True)
    for kind, n, rounds, first in (("oracle", args.seeds, args.rounds, 0),
                                   ("robot", args.robot_seeds, args.robot_rounds, 0),
                                   ("chain", args.chain_seeds, args.chain_rounds, args.chain_from)):
        for seed in range(first, first + n):
            r = run(seed, kind, rounds, args.robot_clearance, args.solver)
            runs.append(r)
            judged = r["first_round_judged_correct"]
            print(f"similar 8 x 13 seed {seed}, {kind}: first solution: {judged} matings judged correct by the "
                  f"verifier; after {r['rounds']} rounds ({r['verifications']} verifications, {r['seconds']} s) "
                  f"neighbour accuracy {r['final_neighbour_accuracy']}", flush=True)
    print(json.dumps({"benchmark": "verify", "runs": runs}))


if __name__ == "__main__":
    main()
