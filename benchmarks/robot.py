"""Robot benchmark: success against rotation error beside the geometric bound, verdicts against truth, speed.

    .venv/bin/python benchmarks/robot.py [--trials 20] [--strategies guarded,transition,tilted,fine]

The guarded and transition strategies move P2 rigidly in the plane at its proposed turn, so they must never
succeed beyond the geometric bound; the fine strategy turns P2 by up to its ``max_turn_deg``, so its bound is
the geometric one plus that.

Ends with one JSON line.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace

import numpy as np
from shapely.geometry import Polygon

from jigsolve.robot.experiments import (SweepConfig, four_piece_assembly, geometric_bound, mate,
                                         mating_pair, rotation_sweep)
from jigsolve.synth.cut import Cut, CutConfig


def confusion(trials: int, cfg: SweepConfig, seed: int = 1) -> dict:
    """Verdicts on true matings (small random pose error) and on wrong ones (another piece in P2's place)."""
    rng = np.random.default_rng(seed)
    table = {"true": {}, "wrong": {}}
    for k in range(trials):
        cut = Cut(CutConfig(3, 3), np.random.default_rng(100 + k))
        fixed = cut.piece_outline(1, 1, 60) * 25.0
        mate_mm = cut.piece_outline(1, 2, 60) * 25.0
        other_rc = [(0, 0), (0, 2), (2, 0), (2, 2), (0, 1), (2, 1)][k % 6]
        other = cut.piece_outline(*other_rc, 60) * 25.0
        other = other - Polygon(other).centroid.coords[0] + Polygon(mate_mm).centroid.coords[0]
        err = (*rng.uniform(-0.3, 0.3, 2), rng.uniform(-1.0, 1.0))
        for kind, moving in (("true", mate_mm), ("wrong", other)):
            v = mate(fixed, moving, err, cfg, seed=k).verdict.value
            table[kind][v] = table[kind].get(v, 0) + 1
    return table


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--angles", default="0,0.5,1,1.5,2,3,4,5,6,7,8")
    ap.add_argument("--strategies", default="guarded,transition,tilted,fine",
                    help="strategies of the rotation sweep and the verdicts ('none': only the four-piece blocks)")
    args = ap.parse_args()
    base = SweepConfig()
    angles = [float(a) for a in args.angles.split(",")]
    fixed, moving = mating_pair(base)
    res = {}
    for strategy in [x for x in args.strategies.split(",") if x and x != "none"]:
        cfg = replace(base, strategy=strategy)
        t0 = time.perf_counter()
        sweep = rotation_sweep(angles, args.trials, cfg)
        per_attempt = (time.perf_counter() - t0) / (len(angles) * args.trials)
        res[strategy] = {"success_rate": {f"{a:g}": r["success_rate"] for a, r in sweep.items()},
                         "seconds_per_attempt": round(per_attempt, 3), "confusion": confusion(args.trials, cfg)}
    bound = {s: geometric_bound(fixed, moving, base.scene.clearance_mm, sign=s) for s in (1, -1)}
    bound_no_shift = {s: geometric_bound(fixed, moving, base.scene.clearance_mm, sign=s, search_mm=0.0)
                      for s in (1, -1)}
    def limit(strategy):
        return max(bound.values()) + (base.fine.max_turn_deg if strategy == "fine" else 0.0)
    never_beats = all(rate == 0 for strategy, r in res.items() for a, rate in r["success_rate"].items()
                      if float(a) > limit(strategy))
    # Four-piece blocks: the fourth piece aimed from the encoders or at its solution pose, and mated tilted (its
    # corner nearest P1 down, the default) or level.
    variants = {"sensed": ("sensed", "tilted"), "vision": ("vision", "tilted"), "sensed_level": ("sensed", None)}
    four, four_secs, four_ok = {}, {}, {}
    for name, (plan, fourth) in variants.items():
        t0 = time.perf_counter()
        four[name] = [four_piece_assembly(base, seed=k, plan=plan, fourth_strategy=fourth) for k in range(args.trials)]
        four_secs[name] = (time.perf_counter() - t0) / max(1, args.trials)
        four_ok[name] = sum(f["success"] for f in four[name])
    sc = base.scene
    print(f"two {base.cell_mm:g} mm pieces, {sc.thickness_mm:g} mm thick, clearance {sc.clearance_mm:g} mm, "
          f"{args.trials} trials per angle (random sign, translation error up to {base.translation_residual_mm} mm):")
    print("  angle, deg:  " + "  ".join(f"{a:5g}" for a in angles))
    for strategy, r in res.items():
        print(f"  {strategy:11s} " + "  ".join(f"{r['success_rate'][f'{a:g}']:5.0%}" for a in angles)
              + f"   {r['seconds_per_attempt']} s per attempt")
    print(f"geometric bound (best shift within 1 mm): +{bound[1]:.2f} / -{bound[-1]:.2f} deg; with no shift: "
          f"+{bound_no_shift[1]:.2f} / -{bound_no_shift[-1]:.2f} deg (fine: plus its {base.fine.max_turn_deg:g} deg of "
          f"turning); simulation never beats it: {never_beats}")
    for strategy, r in res.items():
        print(f"verdicts, {strategy}: true matings {r['confusion']['true']}, wrong matings {r['confusion']['wrong']}")
    for name, (plan, fourth) in variants.items():
        blocks = four[name]
        mis = [f["corner_misfit_mm"] for f in blocks]
        aim = ("P4 aimed where P2 and P3, by the encoders, say it must go" if plan == "sensed"
               else "P4 aimed at its solution pose")
        how = "mated tilted, its corner nearest P1 down" if fourth == "tilted" else f"mated by {base.strategy} moves"
        print(f"four-piece 2 x 2 blocks, {name} ({aim}, {how}; robot error up to 0.3 mm and 1 deg): "
              f"{four_ok[name]} of {len(blocks)} assembled; the fourth piece met a corner misalignment of "
              f"{min(mis):.2f} to {max(mis):.2f} mm (worst-case bound {blocks[0]['misfit_bound_mm']:.2f} mm); "
              f"{four_secs[name]:.1f} s per block")
        fails = [f for f in blocks if not f["success"]]
        if fails:
            print("  failed blocks (verdicts of P2, P3, P4; misalignment): "
                  + "; ".join(f"{f['verdicts']} {f['corner_misfit_mm']:.2f} mm" for f in fails))
    print(json.dumps({"benchmark": "robot", "trials": args.trials, "strategies": res,
                      "four_piece": {name: {"assembled": four_ok[name], "trials": len(four[name]),
                                            "seconds_per_block": round(four_secs[name], 2), "blocks": four[name]}
                                     for name in variants},
                      "geometric_bound_deg": {"plus": round(bound[1], 2), "minus": round(bound[-1], 2)},
                      "geometric_bound_no_shift_deg": {"plus": round(bound_no_shift[1], 2),
                                                       "minus": round(bound_no_shift[-1], 2)},
                      "never_beats_bound": never_beats}))


if __name__ == "__main__":
    main()
