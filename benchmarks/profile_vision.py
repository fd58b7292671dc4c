"""Where the vision stage spends its time (issue 22, item 1): each step's share on one core, beside the decode.

    .venv/bin/python benchmarks/profile_vision.py [--sets synthetic-1000,tart-324]

Each set's scans go through `extract_pieces` on one worker under cProfile, and each step's cumulative time is
read off the profile: decoding, the whole-sheet segmentation (and its parts: the background field, the faint
print cue, splitting touching pieces, the thresholds), each blob's sub-pixel boundary and its colours (on the
blob's crop), the breakpoints, the sides.  cProfile slows Python-level code more than OpenCV's, so the shares
matter more than the seconds; the wall time without the profiler is given too, on one worker and on two.
synthetic-1000 is the 25 x 40 puzzle of `benchmarks/solve.py --part synthetic` (seed 0, 250 px, 30 pieces a
sheet), generated into bench-out/profile/ (git-ignored).  Ends with one JSON line.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import pstats
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
OUT = ROOT / "bench-out" / "profile"
# step -> (file suffix, function name) whose cumulative time is the step's
STEPS = {"decode": ("vision/image.py", "read_image"), "segment": ("vision/segment.py", "segment"),
         "  background field": ("vision/segment.py", "background_field"),
         "  faint print": ("vision/segment.py", "faint_print"),
         "  touching pieces": ("vision/segment.py", "split_touching"),
         "  thresholds (Otsu)": ("skimage/filters/thresholding.py", "threshold_otsu"),
         "boundary": ("vision/contour.py", "piece_boundary"),
         "  iso-line (find_contours)": ("skimage/measure/_find_contours.py", "find_contours"),
         "colours": ("vision/colour.py", "boundary_reading"), "breakpoints": ("vision/corners.py", "find_breakpoints"),
         "sides": ("vision/pipeline.py", "sides_at_breakpoints")}


def sources(name: str) -> list[str]:
    """The images of a case: the synthetic 1000 (made once, in bench-out/profile/) or a folder of ../shared/data."""
    from jigsolve.vision.pipeline import collect_inputs

    if name == "synthetic-1000":
        from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth

        folder = OUT / name
        if not (folder / "ground_truth.json").exists():
            make_synth(SynthConfig(cut=CutConfig(25, 40), scan=ScanConfig(px=250, per_sheet=30), seed=0)).write(
                folder, workers=2)
        return collect_inputs([str(folder)])[0]
    if not (DATA / name).is_dir():
        sys.exit(f"benchmarks: the real scans folder {DATA / name} is missing")
    return collect_inputs([str(DATA / name)])[0]


def _cumulative(stats: pstats.Stats, where: str, name: str) -> float:
    return sum(v[3] for (file, _, func), v in stats.stats.items()   # type: ignore[attr-defined]
               if func == name and file.replace("\\", "/").endswith(where))


def profile_set(name: str) -> dict:
    import cv2

    from jigsolve.vision import extract_pieces

    images = sources(name)
    t = time.perf_counter()
    for s in images:
        cv2.imread(s, cv2.IMREAD_COLOR)
    decode = time.perf_counter() - t
    t = time.perf_counter()
    res = extract_pieces(images, workers=1)
    wall = time.perf_counter() - t
    t = time.perf_counter()
    extract_pieces(images, workers=2)
    wall2 = time.perf_counter() - t
    prof = cProfile.Profile()
    prof.enable()
    extract_pieces(images, workers=1)
    prof.disable()
    stats = pstats.Stats(prof)
    total = _cumulative(stats, "vision/pipeline.py", "extract_pieces")
    steps = {k: round(_cumulative(stats, *v), 2) for k, v in STEPS.items()}
    return {"set": name, "scans": len(images), "pieces": len(res.solution.pieces), "decode_s": round(decode, 2),
            "vision_s": round(wall, 2), "vision_2_workers_s": round(wall2, 2),
            "ratio_to_decode": round(wall / decode, 1),
            "profiled_s": round(total, 2), "steps_s": steps,
            "steps_share": {k: round(v / total, 3) for k, v in steps.items()}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sets", default="synthetic-1000,tart-324")
    args = ap.parse_args()
    rows = []
    for name in [s for s in args.sets.split(",") if s]:
        rows.append(profile_set(name))
        r = rows[-1]
        print(f"{name}: {r['pieces']} pieces from {r['scans']} scans; vision {r['vision_s']} s on one core, decode "
              f"{r['decode_s']} s ({r['ratio_to_decode']}x)", file=sys.stderr)
        for k, v in r["steps_s"].items():
            print(f"  {k:28s} {v:7.2f} s  {100 * r['steps_share'][k]:5.1f} %", file=sys.stderr)
    print(json.dumps({"benchmark": "profile_vision", "sets": rows}))


if __name__ == "__main__":
    main()
