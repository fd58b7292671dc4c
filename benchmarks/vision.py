"""Vision benchmark: synthetic accuracy, smoothing comparison, real scans, speed.

    .venv/bin/python benchmarks/vision.py                 # everything (about 10 minutes)
    .venv/bin/python benchmarks/vision.py --part synthetic --pieces 1000 --seeds 4
    .venv/bin/python benchmarks/vision.py --part smoothing
    .venv/bin/python benchmarks/vision.py --part real
    .venv/bin/python benchmarks/vision.py --part pictured [--board white]   # solve.py's pictured puzzles

Synthetic sets and real-scan overlays go to bench-out/vision/ (git-ignored).
Ends with one JSON line holding every number printed.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import time
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import LineString

from jigsolve.score import match_pieces
from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
from jigsolve.synth.scan import apply_pose
from jigsolve.vision import VisionConfig, collect_inputs, extract_pieces
from jigsolve.evaluate import vision_accuracy
from solve import PICTURE_CASES   # benchmarks/solve.py's pictured cases, the script's own folder

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
OUT = ROOT / "bench-out" / "vision"

# Folders of ../shared/data with the counts (corner, edge, interior) their grid implies, or None where
# the grid is unknown or pieces are missing (counts are then reported, not judged).
REAL = {
    "toystory-48": (4, 20, 24), "starwars-48": (4, 20, 24), "starwars-48-green": (4, 20, 24),
    "bluesclues-24": None,  # two photos of the same 24 pieces (4 x 6: 4/12/8 each) and assembled.jpg
    "tart-324": (4, 64, 256), "sartore-64-masks": (4, 24, 36), "horses-numbered-104": (4, 34, 66),
    "toystory-back-48": None, "angrybirds-24": None,
    "blue-9-300dpi": None, "blue-9-600dpi": None, "blue-9-blackbg": None,
    "pokemon-pink": None, "owl-300": None, "feather-300": None, "shining-500": None, "animals-513": None,
    "atsmon-varon-572": None, "angrybirds-back-crops": None,
}
BACKS = {"toystory-back-48", "horses-numbered-104", "angrybirds-back-crops"}


def kinds(pieces) -> list[int]:
    k = [p.kind for p in pieces]
    return [k.count("corner"), k.count("edge"), k.count("interior")]


def synthetic(pieces: int, seeds: int, px: float, cfg: VisionConfig, similar: bool = False) -> dict:
    """Generate ``seeds`` sets totalling about ``pieces`` pieces, extract and compare with the truth."""
    per = max(4, pieces // seeds)
    rows = max(2, int(math.sqrt(per / 1.6)))
    cols = max(2, round(per / rows))
    totals = {"truth_pieces": 0, "found": 0, "classes_right": 0, "corner_errors": [], "seconds": 0.0}
    for seed in range(seeds):
        out = OUT / f"synth_{int(px)}_{seed}"
        shutil.rmtree(out, ignore_errors=True)
        synth = make_synth(SynthConfig(cut=CutConfig(rows, cols, similar=similar),
                                       scan=ScanConfig(px=px, per_sheet=30), seed=seed))
        synth.write(out, workers=2)
        t = time.perf_counter()
        res = extract_pieces(collect_inputs([str(out)])[0], cfg)
        totals["seconds"] += time.perf_counter() - t
        acc = vision_accuracy(res.solution, synth.truth, truth_dir=out)
        totals["truth_pieces"] += acc.truth_pieces
        totals["found"] += acc.found
        totals["classes_right"] += acc.classes_right
        totals["corner_errors"].append(acc.corner_errors)
    e = np.concatenate(totals.pop("corner_errors"))
    n = totals["truth_pieces"]
    return {**totals, "grid": f"{rows}x{cols}", "seeds": seeds, "px": px,
            "corners_within_1.5pct": round(float((e < 0.015).mean()), 5),
            "corner_error_median_pct": round(float(np.median(e)) * 100, 3),
            "corner_error_p99.5_pct": round(float(np.percentile(e, 99.5)) * 100, 3),
            "corner_error_max_pct": round(float(e.max()) * 100, 3),
            "side_classes_all_right": round(totals["classes_right"] / max(1, totals["found"]), 5),
            "pieces_per_second": round(n / totals["seconds"], 1), "seconds": round(totals["seconds"], 2)}


def smoothing(px: float, seed: int = 1) -> dict:
    """Corner error, side fidelity (RMS distance of side samples to the true cut) and the true-mate
    residual (RMS distance between the two sides of each true mating, both placed by the truth) for each
    smoothing."""
    out = OUT / f"smooth_{int(px)}"
    shutil.rmtree(out, ignore_errors=True)
    synth = make_synth(SynthConfig(cut=CutConfig(6, 8), scan=ScanConfig(px=px, per_sheet=24), seed=seed))
    synth.write(out, workers=2)
    sources = collect_inputs([str(out)])[0]
    cell = {pl.piece: (pl.row, pl.col) for pl in synth.truth.puzzles[0].placements}
    transform = {pl.piece: pl.transform for pl in synth.truth.puzzles[0].placements}
    result = {}
    for name, cfg in [("none", VisionConfig(smoothing="none")), ("gaussian", VisionConfig(smoothing="gaussian")),
                      ("strip eps=0.7", VisionConfig(smoothing="strip", epsilon=0.7)),
                      ("strip eps=0.4", VisionConfig(smoothing="strip", epsilon=0.4))]:
        t = time.perf_counter()
        res = extract_pieces(sources, cfg)
        secs = time.perf_counter() - t
        acc = vision_accuracy(res.solution, synth.truth, truth_dir=out)
        match = match_pieces(res.solution, synth.truth, truth_dir=out)
        placed, fidelity = {}, []
        for p in res.solution.pieces:
            tid = match[p.id]
            r, c = cell[tid]
            ref = synth.outline_px(0, r, c)
            line = LineString(np.vstack([ref, ref[:1]]))
            sides = [apply_pose(transform[tid], s.points + p.centroid) for s in p.sides]
            placed[(r, c)] = sides
            fidelity += [float(np.sqrt(np.mean(shapely.distance(shapely.points(q), line) ** 2))) for q in sides]
        mates = []
        for (r, c), sa in placed.items():
            for nb in ((r, c + 1), (r + 1, c)):
                if nb in placed:
                    mates.append(min(float(np.sqrt(np.mean(shapely.distance(shapely.points(x), LineString(y)) ** 2)))
                                     for x in sa for y in placed[nb]))
        result[name] = {"corner_error_p99.5_pct": acc.as_dict()["corner_error_p99.5_pct"],
                        "side_rms_px": round(float(np.median(fidelity)), 3),
                        "true_mate_rms_px": round(float(np.median(mates)), 3), "seconds": round(secs, 2)}
    return result


def pictured(background: str, seeds: int = 3) -> dict:
    """Vision alone on the pictured puzzles of ``benchmarks/solve.py --part picture`` on one board: pieces
    found, pieces with all four sides right, corners within 1.5 % and over 5 % of a side."""
    errors, found, truth, classes = [], 0, 0, 0
    for rows, cols, kw in PICTURE_CASES:
        for picture in ("astronaut", "coffee"):
            for seed in range(seeds):
                out = OUT / f"pictured_{rows}x{cols}_{picture}_{background}_{seed}"
                shutil.rmtree(out, ignore_errors=True)
                synth = make_synth(SynthConfig(cut=CutConfig(rows, cols, **kw), scan=ScanConfig(
                    px=150, per_sheet=30, picture=picture, background=background), seed=seed))
                synth.write(out, workers=2)
                acc = vision_accuracy(extract_pieces(collect_inputs([str(out)])[0]).solution, synth.truth,
                                      truth_dir=out)
                errors.append(acc.corner_errors)
                found, truth, classes = found + acc.found, truth + acc.truth_pieces, classes + acc.classes_right
                print(f"  {out.name}: {acc.found} of {acc.truth_pieces} found, {acc.classes_right} with four sides "
                      f"right, corners within 1.5 %: {acc.corners_within:.3f}", flush=True)
    e = np.concatenate(errors)
    return {"background": background, "truth_pieces": truth, "found": found, "four_sides_right": classes,
            "corners_within_1.5pct": round(float((e < 0.015).mean()), 4), "corners_over_5pct": int((e > 0.05).sum())}


def real(folders: list[str]) -> dict:
    out = {}
    for folder in folders:
        path = DATA / folder
        if not path.is_dir():
            raise SystemExit(f"{path} is missing: the real scans live in ../shared/data beside the project")
        cfg = VisionConfig(back=folder in BACKS)
        sources, _ = collect_inputs([str(path)])
        t = time.perf_counter()
        res = extract_pieces(sources, cfg)
        secs = time.perf_counter() - t
        reasons: dict[str, int] = {}
        for r in res.solution.rejected:
            key = r["reason"].split(" (")[0]
            reasons[key] = reasons.get(key, 0) + 1
        per_image = {Path(s).name: kinds([p for p in res.solution.pieces if p.source == s]) for s in res.sources}
        got = kinds(res.solution.pieces)
        want = REAL.get(folder)
        out[folder] = {"pieces": len(res.solution.pieces), "corner_edge_interior": got,
                       "expected": list(want) if want else None,
                       "matches_grid": (got == list(want)) if want else None,
                       "rejected": reasons, "errors": res.errors, "per_image": per_image,
                       "seconds": round(secs, 2), "pieces_per_second": round(len(res.solution.pieces) / secs, 1)}
        print(f"  {folder}: {len(res.solution.pieces)} pieces {got}" + (f" (grid implies {list(want)})" if want else "")
              + f", rejected {reasons}, {secs:.1f} s")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description="vision benchmark")
    ap.add_argument("--part", choices=["all", "synthetic", "smoothing", "real", "pictured"], default="all")
    ap.add_argument("--board", default="white", help="--part pictured: the board (default: white, a scanner lid)")
    ap.add_argument("--pieces", type=int, default=1000, help="synthetic pieces in all, over --seeds sets")
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--folders", default=",".join(REAL), help="real folders, comma-separated")
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    report: dict = {"benchmark": "vision"}
    if args.part in ("all", "synthetic"):
        for px in (250, 100):
            r = synthetic(args.pieces, args.seeds, px, VisionConfig())
            report[f"synthetic_{px}px"] = r
            print(f"synthetic {px} px: {r['found']}/{r['truth_pieces']} found, corners within 1.5 %: "
                  f"{100 * r['corners_within_1.5pct']:.2f} % (max {r['corner_error_max_pct']} %), side classes all "
                  f"right for {100 * r['side_classes_all_right']:.2f} % of pieces, {r['pieces_per_second']} pieces/s")
        r = synthetic(max(48, args.pieces // 4), 1, 250, VisionConfig(), similar=True)
        report["synthetic_similar_250px"] = r
        print(f"synthetic --similar 250 px: {r['found']}/{r['truth_pieces']}, corners within 1.5 %: "
              f"{100 * r['corners_within_1.5pct']:.2f} %, classes {100 * r['side_classes_all_right']:.2f} %")
        # Speed on one sheet of 30 pieces at scanner resolution.
        out = OUT / "sheet30"
        shutil.rmtree(out, ignore_errors=True)
        make_synth(SynthConfig(cut=CutConfig(5, 6), scan=ScanConfig(px=250, per_sheet=30), seed=9)).write(out)
        t = time.perf_counter()
        res = extract_pieces(collect_inputs([str(out)])[0])
        secs = time.perf_counter() - t
        report["sheet_of_30"] = {"pieces": len(res.solution.pieces), "seconds": round(secs, 2),
                                 "pieces_per_second": round(len(res.solution.pieces) / secs, 1)}
        print(f"one sheet of 30 pieces at 250 px: {secs:.2f} s ({len(res.solution.pieces) / secs:.1f} pieces/s)")
    if args.part in ("all", "smoothing"):
        report["smoothing"] = {f"{px}px": smoothing(px) for px in (250, 100)}
        for px, rows in report["smoothing"].items():
            for name, r in rows.items():
                print(f"smoothing {px} {name}: {r}")
    if args.part in ("all", "pictured"):
        r = report["pictured"] = pictured(args.board)
        print(f"pictured on {args.board}: {r['found']} of {r['truth_pieces']} found, {r['four_sides_right']} with four "
              f"sides right, corners within 1.5 %: {r['corners_within_1.5pct']}, over 5 %: {r['corners_over_5pct']}")
    if args.part in ("all", "real"):
        print("real scans:")
        report["real"] = real([f for f in args.folders.split(",") if f])
    print(json.dumps(report))


if __name__ == "__main__":
    main()
