"""Issue 22's speed targets, each measured in one run beside the decode time of the same images.

    .venv/bin/python benchmarks/speed.py [--runs 3] [--cases synthetic-1000,toystory-48]

- synthetic-1000: the 25 x 40 puzzle of `benchmarks/solve.py --part synthetic` (seed 0, 250 px, 30 pieces a
  sheet, 34 sheets), from its images to `solution.json` (`jigsolve.solve` on two workers, then
  `write_solution`), with each stage's time.  Goal: under 20 s, and within 4 times the decode.
- toystory-48: `jigsolve solve ../shared/data/toystory-48` end to end with all its outputs, in a fresh
  process.  Goal: under 3.0 s, a third of PuzzleSolver 2019's 9.0 s on this machine (issue 22).

The decode time is every image read by OpenCV one after another on one core.  Each case runs ``--runs`` times
in turn; the median is reported, and every run's time beside it.  Outputs go to bench-out/speed/, the
synthetic images to bench-out/profile/ (both git-ignored).
Ends with one JSON line.
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

from profile_vision import sources   # the same images as the vision profile (this folder is on the path)

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
OUT = ROOT / "bench-out" / "speed"
GOALS = {"synthetic-1000": 20.0, "toystory-48": 3.0}


def decode_seconds(images: list[str]) -> float:
    """Every image read by OpenCV, one after another on one core."""
    import cv2

    t = time.perf_counter()
    for s in images:
        cv2.imread(s, cv2.IMREAD_COLOR)
    return time.perf_counter() - t


def to_solution_json(images: list[str], out: Path) -> dict:
    """``jigsolve.solve`` on two workers and ``solution.json`` written: the wall time and each stage's."""
    import jigsolve
    from jigsolve.model import write_solution

    out.mkdir(parents=True, exist_ok=True)
    t = time.perf_counter()
    res = jigsolve.solve(images, workers=2)
    t_write = time.perf_counter()
    write_solution(res.solution, out / "solution.json")
    end = time.perf_counter()
    return {"seconds": round(end - t, 2), "complete": res.complete,
            "stages": {**res.timings, "write solution.json": round(end - t_write, 3)}}


def cli_end_to_end(folder: Path, out: Path) -> dict:
    """``jigsolve solve FOLDER --out OUT --force --quiet`` in a fresh process: its wall time and exit code."""
    exe = Path(sys.executable).with_name("jigsolve")
    cmd = [str(exe), "solve", str(folder), "--out", str(out), "--force", "--quiet"]
    t = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    return {"seconds": round(time.perf_counter() - t, 2), "exit": proc.returncode}


def run_case(case: str, runs: int) -> dict:
    images = sources(case)
    decode = min(decode_seconds(images) for _ in range(2))
    out = OUT / case / "out"
    shutil.rmtree(out, ignore_errors=True)
    results = [to_solution_json(images, out) if case == "synthetic-1000" else cli_end_to_end(DATA / case, out)
               for _ in range(runs)]
    median = statistics.median(r["seconds"] for r in results)
    return {"case": case, "images": len(images), "decode_s": round(decode, 2), "median_s": median,
            "runs_s": [r["seconds"] for r in results], "ratio_to_decode": round(median / decode, 1),
            "goal_s": GOALS.get(case), "goal_met": median < GOALS.get(case, float("inf")),
            "last_run": results[-1]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3, help="runs of each case, taken in turn (default: %(default)s)")
    ap.add_argument("--cases", default="synthetic-1000,toystory-48")
    args = ap.parse_args()
    rows = []
    for case in [c for c in args.cases.split(",") if c]:
        if case not in GOALS:
            sys.exit(f"benchmarks/speed.py: unknown case {case!r}; cases: {', '.join(GOALS)}")
        rows.append(run_case(case, args.runs))
        r = rows[-1]
        print(f"{case}: {r['median_s']} s (runs {r['runs_s']}), decode {r['decode_s']} s ({r['ratio_to_decode']}x); "
              f"goal {r['goal_s']} s: {'met' if r['goal_met'] else 'not met'}", file=sys.stderr)
    print(json.dumps({"benchmark": "speed", "cases": rows}))


if __name__ == "__main__":
    main()
