"""Benchmark of the synthetic generator: speed, truth-vs-image accuracy, likeness to real scans.

    .venv/bin/python benchmarks/generate.py [--rows 25 --cols 40] [--px 250] [--check-sheets 3]

Writes the set into bench-out/generate/ (git-ignored) and ends with one JSON line.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import time
from pathlib import Path

import cv2
import numpy as np

from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
from jigsolve.synth.check import edge_stats, outline_errors

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
REAL = ["toystory-back-48/1.png", "horses-numbered-104/1.png"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=25)
    ap.add_argument("--cols", type=int, default=40)
    ap.add_argument("--px", type=float, default=250)
    ap.add_argument("--per-sheet", type=int, default=30)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--check-sheets", type=int, default=3, help="sheets whose outlines are checked against truth")
    args = ap.parse_args()

    cfg = SynthConfig(cut=CutConfig(args.rows, args.cols), scan=ScanConfig(px=args.px, per_sheet=args.per_sheet),
                      seed=args.seed)
    out = ROOT / "bench-out" / "generate"
    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    synth = make_synth(cfg)
    t1 = time.perf_counter()
    synth.write(out, workers=args.workers)
    t2 = time.perf_counter()
    n = len(synth.truth.pieces)
    print(f"{n} pieces on {len(synth.sheets)} sheets: cut and layout {t1 - t0:.2f} s, "
          f"render and write {t2 - t1:.2f} s ({n / (t2 - t0):.1f} pieces/s)")

    errs = []
    for s in range(min(args.check_sheets, len(synth.sheets))):
        errs += [e for e, _ in outline_errors(synth, s).values()]
    per_piece_max = np.array([e.max() for e in errs])
    allpts = np.concatenate(errs)
    print(f"truth vs image over {len(errs)} pieces: median {np.median(allpts):.3f} px, "
          f"99th percentile {np.percentile(allpts, 99):.3f} px, worst piece {per_piece_max.max():.3f} px")

    synth_edge = edge_stats(cv2.imread(str(out / synth.sheets[0].name))[..., ::-1])
    real_edge = {}
    for name in REAL:
        if (DATA / name).exists():
            real_edge[name] = edge_stats(cv2.imread(str(DATA / name))[..., ::-1])
    print(f"simulated scan: {synth_edge}")
    for name, st in real_edge.items():
        print(f"real {name}: {st}")
    if not real_edge:
        print(f"(real scans not found in {DATA}: no comparison)")

    print(json.dumps({
        "benchmark": "generate", "pieces": n, "workers": args.workers, "sheets": len(synth.sheets), "px": args.px,
        "seconds_layout": round(t1 - t0, 3), "seconds_render_write": round(t2 - t1, 3),
        "pieces_per_second": round(n / (t2 - t0), 2),
        "truth_error_median_px": round(float(np.median(allpts)), 4),
        "truth_error_p99_px": round(float(np.percentile(allpts, 99)), 4),
        "truth_error_max_px": round(float(per_piece_max.max()), 4),
        "pieces_within_1px": int((per_piece_max < 1.0).sum()), "pieces_checked": len(errs),
        "synthetic_edge": synth_edge, "real_edge": real_edge,
    }))


if __name__ == "__main__":
    main()
