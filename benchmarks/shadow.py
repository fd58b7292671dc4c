"""The drop shadow of a phone photo, against the truth: synthetic puzzles rendered with a shadow on pale boards,
solved with the shadow taken off (the default) and left on, scored against their ground truth.

    .venv/bin/python benchmarks/shadow.py [--seeds 3] [--shadow 8] [--rows 8 --cols 13]

For each board and seed: the shadow vector vision measured, the pieces found, and for both settings the mutual
best fraction, the neighbour accuracy and whether the grid is perfect. Ends with one JSON line.
"""

from __future__ import annotations

import argparse
import json
import shutil
import time
from pathlib import Path

from jigsolve.assemble import AssemblyConfig, assemble
from jigsolve.score import score
from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
from jigsolve.vision import ShadowConfig, VisionConfig, collect_inputs, extract_pieces

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "bench-out" / "shadow"


def one(rows: int, cols: int, seed: int, background: str, picture: str, shadow: float) -> dict:
    out = OUT / f"{rows}x{cols}_{background}_{picture}_{shadow:g}_{seed}"
    shutil.rmtree(out, ignore_errors=True)
    synth = make_synth(SynthConfig(cut=CutConfig(rows, cols), seed=seed,
                                   scan=ScanConfig(per_sheet=20, background=background, picture=picture,
                                                   shadow=shadow)))
    synth.write(out, workers=2)
    row: dict = {"grid": f"{rows}x{cols}", "seed": seed, "background": background, "picture": picture,
                 "shadow_px": shadow}
    for name, enabled in (("taken_off", True), ("left_on", False)):
        t0 = time.perf_counter()
        res = extract_pieces(collect_inputs([str(out)])[0], VisionConfig(shadow=ShadowConfig(enabled=enabled)),
                             workers=2)
        pieces = list(res.solution.pieces)
        asm = assemble(pieces, AssemblyConfig(), workers=2)
        sc = score(asm.solution, synth.truth, truth_dir=out)
        row[name] = {"found": len(pieces), "measured": sorted({b.shadow for b in res.blobs}),
                     "mutual_best": asm.solution.stats["assembly"].get("mutual_best_fraction"),
                     "complete": asm.complete, "perfect": sc.perfect,
                     "neighbour_accuracy": round(sc.neighbour_accuracy, 4),
                     "seconds": round(time.perf_counter() - t0, 1)}
    print(f"{row['grid']} {background} {picture} seed {seed}: measured {row['taken_off']['measured']}; "
          + "; ".join(f"{k}: perfect {row[k]['perfect']}, neighbour {row[k]['neighbour_accuracy']}, mutual "
                      f"{row[k]['mutual_best']}" for k in ("taken_off", "left_on")), flush=True)
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--shadow", type=float, default=8.0, help="shadow length, px (owl-300's photos: 6-8)")
    ap.add_argument("--rows", type=int, default=8)
    ap.add_argument("--cols", type=int, default=13)
    ap.add_argument("--cases", default="mint:chelsea,lightblue:chelsea,mint:plain",
                    help="board:picture pairs, comma-separated")
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    runs = [one(args.rows, args.cols, seed, bg, pic, args.shadow)
            for bg, pic in (c.split(":") for c in args.cases.split(","))
            for seed in range(args.seeds)]
    summary = {k: {"perfect": sum(r[k]["perfect"] for r in runs),
                   "mean_neighbour_accuracy": round(sum(r[k]["neighbour_accuracy"] for r in runs) / len(runs), 4)}
               for k in ("taken_off", "left_on")}
    print(json.dumps({"benchmark": "shadow", "runs": len(runs), **summary, "details": runs}))


if __name__ == "__main__":
    main()
