"""Robot benchmark: success against rotation error beside the geometric bound, verdicts against truth, speed.

    .venv/bin/python benchmarks/robot.py [--trials 20]

Ends with one JSON line.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from shapely.geometry import Polygon

from jigsolve.robot.controllers import attempt_mating
from jigsolve.robot.experiments import SweepConfig, geometric_bound, mating_pair, rotation_sweep
from jigsolve.synth.cut import Cut, CutConfig


def confusion(trials: int, seed: int = 1) -> dict:
    """Verdicts on true matings (small random pose error) and on wrong ones (another piece in P2's place)."""
    rng = np.random.default_rng(seed)
    table = {"true": {}, "wrong": {}}
    for k in range(trials):
        cut = Cut(CutConfig(3, 3), np.random.default_rng(100 + k))
        fixed = cut.piece_outline(1, 1, 60) * 25.0
        mate = cut.piece_outline(1, 2, 60) * 25.0
        other_rc = [(0, 0), (0, 2), (2, 0), (2, 2), (0, 1), (2, 1)][k % 6]
        other = cut.piece_outline(*other_rc, 60) * 25.0
        other = other - Polygon(other).centroid.coords[0] + Polygon(mate).centroid.coords[0]
        err = (*rng.uniform(-0.05, 0.05, 2), rng.uniform(-0.5, 0.5))
        for kind, moving in (("true", mate), ("wrong", other)):
            v = attempt_mating(fixed, moving, err, seed=k).verdict.value
            table[kind][v] = table[kind].get(v, 0) + 1
    return table


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--angles", default="0,0.5,1,1.5,2,3,4,5,6")
    args = ap.parse_args()
    cfg = SweepConfig()
    angles = [float(a) for a in args.angles.split(",")]
    fixed, moving = mating_pair(cfg)
    t0 = time.perf_counter()
    sweep = rotation_sweep(angles, args.trials, cfg)
    t_sweep = time.perf_counter() - t0
    per_attempt = t_sweep / (len(angles) * args.trials)
    bound = {s: geometric_bound(fixed, moving, cfg.scene.clearance_mm, sign=s) for s in (1, -1)}
    bound_no_shift = {s: geometric_bound(fixed, moving, cfg.scene.clearance_mm, sign=s, search_mm=0.0)
                      for s in (1, -1)}
    never_beats = all(r["success_rate"] == 0 for a, r in sweep.items() if a > max(bound.values()))
    conf = confusion(args.trials)
    print(f"two {cfg.cell_mm:g} mm pieces, {cfg.scene.thickness_mm:g} mm thick, clearance {cfg.scene.clearance_mm:g} mm,"
          f" {args.trials} trials per angle (random sign, translation error up to {cfg.translation_residual_mm} mm):")
    for a, r in sweep.items():
        print(f"  {a:4.1f} deg: guarded move succeeds {r['success_rate']:.0%}")
    print(f"geometric bound (any shift within 1 mm): +{bound[1]:.2f} / -{bound[-1]:.2f} deg; with no shift: "
          f"+{bound_no_shift[1]:.2f} / -{bound_no_shift[-1]:.2f} deg; simulation never beats it: {never_beats}")
    print(f"verdicts on true matings {conf['true']}, on wrong matings {conf['wrong']}")
    print(f"time per mating attempt {per_attempt:.3f} s")
    print(json.dumps({"benchmark": "robot", "trials": args.trials,
                      "success_rate": {f"{a:g}": r["success_rate"] for a, r in sweep.items()},
                      "geometric_bound_deg": {"plus": round(bound[1], 2), "minus": round(bound[-1], 2)},
                      "geometric_bound_no_shift_deg": {"plus": round(bound_no_shift[1], 2),
                                                       "minus": round(bound_no_shift[-1], 2)},
                      "never_beats_bound": never_beats, "confusion": conf,
                      "seconds_per_attempt": round(per_attempt, 4)}))


if __name__ == "__main__":
    main()
