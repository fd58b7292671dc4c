"""Global assembly benchmark: synthetic puzzles solved perfectly, speed per stage, real scans.

    .venv/bin/python benchmarks/solve.py --part synthetic [--seeds104 20 --seeds1000 5]
    .venv/bin/python benchmarks/solve.py --part real [--sets solved]   # every folder of ../shared/data
    .venv/bin/python benchmarks/solve.py --part missing    # synthetic sets with pieces missing, grid given
    .venv/bin/python benchmarks/solve.py --part strips     # 1 x N and 2 x N, N = 2..10, 3 seeds each
    .venv/bin/python benchmarks/solve.py --part picture    # template-cut and --similar pictured puzzles
    .venv/bin/python benchmarks/solve.py --part lid        # plain white pieces on a white scanner lid
    .venv/bin/python benchmarks/solve.py --part large      # 50 x 100 = 5000 pieces: perfect, time, peak memory

Outputs go to bench-out/solve/ (git-ignored); judge each real solution.png by eye.  Ends with one JSON line.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import resource
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from jigsolve.assemble import AssemblyConfig, assemble, solve_atsp_heuristic
from jigsolve.assemble.frame import frame_costs, tour_cost
from jigsolve.assemble.sides import PairCost
from jigsolve.match import all_pairs
from jigsolve.score import score
from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
from jigsolve.vision import collect_inputs, extract_pieces

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
OUT = ROOT / "bench-out" / "solve"
# folder: (extra arguments of jigsolve solve, the puzzle's grid, pieces present); grids from each folder's README
REAL = {
    "toystory-48": ([], (6, 8), 48), "starwars-48": ([], (6, 8), 48), "starwars-48-green": ([], (6, 8), 48),
    "bluesclues-24/puzzle1_1.jpg": ([], (4, 6), 24), "bluesclues-24/puzzle1_2.jpg": ([], (4, 6), 24),
    "horses-numbered-104": (["--back"], (8, 13), 104), "tart-324": (["--rows", "18", "--cols", "18"], (18, 18), 324),
    # pieces missing: the grid must be given
    "toystory-back-48": (["--back", "--rows", "6", "--cols", "8"], (6, 8), 33),
    "angrybirds-24": (["--rows", "4", "--cols", "6"], (4, 6), 16),
    # phone photos taken at different distances (piece sizes 0.86 to 1.10 of the median); grid not stated
    "pokemon-pink": ([], None, None),
    # 300 pieces (40 x 7 + 20); 15 x 20 is the only grid of 300 with the photos' aspect
    "feather-300": ([], (15, 20), 300), "owl-300": ([], (15, 20), 300),
    "shining-500": ([], (20, 25), 500), "animals-513": ([], None, 513),
    # both sides of each piece, front and back in one folder
    "atsmon-varon-572": ([], None, 572),
    # an 8 x 8 block from a larger puzzle's corner, a 3 x 3 block and 10 loose backs: no frame (issue 20)
    "sartore-64-masks": ([], None, 64),
    "blue-9-300dpi": ([], None, 9), "blue-9-600dpi": ([], None, 9), "blue-9-blackbg": ([], None, 9),
    "angrybirds-back-crops": (["--back"], None, 10),
}
# the sets solved (or partly, where pieces are missing), whose verdicts and cells must not change
SOLVED = ("toystory-48", "starwars-48", "starwars-48-green", "bluesclues-24/puzzle1_1.jpg",
          "bluesclues-24/puzzle1_2.jpg", "horses-numbered-104", "tart-324", "toystory-back-48", "angrybirds-24",
          "pokemon-pink", "feather-300", "sartore-64-masks", "blue-9-300dpi", "blue-9-600dpi", "blue-9-blackbg",
          "angrybirds-back-crops")


def expected_kinds(grid: tuple[int, int] | None) -> dict | None:
    """Corner, edge and interior pieces of a whole puzzle of that grid."""
    if grid is None:
        return None
    r, c = grid
    if min(r, c) == 1:
        return {"corner": 2 if max(r, c) > 1 else 1, "edge": max(r, c) - 2, "interior": 0}
    return {"corner": 4, "edge": 2 * (r + c) - 8, "interior": (r - 2) * (c - 2)}


def exit_against_truth(runs: list[dict]) -> dict:
    """How often the exit code claims more, or less, than the truth: complete (exit 0) but not perfect, and
    perfect but not complete (exit 1), over runs with a ``complete`` and a ``perfect`` field."""
    runs = [r for r in runs if "complete" in r]
    return {"runs": len(runs), "complete_and_wrong": sum(bool(r["complete"]) and not r["perfect"] for r in runs),
            "right_not_complete": sum(bool(r["perfect"]) and not r["complete"] for r in runs)}


def synthetic(rows: int, cols: int, seed: int, px: float = 250.0, similar: bool = False, template: bool = False,
              picture: str = "plain", background: str = "black", frame_check: bool = True) -> dict:
    board = "" if background == "black" else f"_{background}"
    out = OUT / (f"synth_{rows}x{cols}_{int(px)}_{int(similar)}{board}_{seed}" if not (template or picture != "plain")
                 else f"picture_{rows}x{cols}_{'template' if template else 'similar' if similar else 'free'}_"
                 f"{picture}_{background}_{seed}")
    shutil.rmtree(out, ignore_errors=True)
    synth = make_synth(SynthConfig(cut=CutConfig(rows, cols, similar=similar, template=template),
                                   scan=ScanConfig(px=px, per_sheet=30, picture=picture, background=background),
                                   seed=seed))
    synth.write(out, workers=2)
    t0 = time.perf_counter()
    res = extract_pieces(collect_inputs([str(out)])[0], workers=2)
    t_vision = time.perf_counter() - t0
    pieces = list(res.solution.pieces)
    asm = assemble(pieces, AssemblyConfig(), workers=2)
    total = time.perf_counter() - t0
    sc = score(asm.solution, synth.truth, truth_dir=out)
    frame_heuristic_same = None
    if asm.frame is not None and frame_check:   # matches again: off where the peak memory is measured
        mended = list(asm.solution.pieces)    # with the repair's breakpoints, as the frame cycle had them
        cost = PairCost(mended, all_pairs(mended))
        frame = list(asm.frame.cycle)
        M = frame_costs(frame, cost)
        exact_cost = tour_cost(M, list(range(len(frame))))
        frame_heuristic_same = bool(abs(tour_cost(M, solve_atsp_heuristic(M)) - exact_cost) < 1e-9)
    return {"grid": f"{rows}x{cols}", "seed": seed, "px": px, "similar": similar, "template": template,
            "picture": picture, "background": background, "found": len(pieces), "complete": asm.complete,
            "perfect": sc.perfect, "sure": (asm.solution.stats["assembly"].get("confidence") or [{}])[0].get("sure"),
            "neighbour_accuracy": round(sc.neighbour_accuracy, 4), "direct_accuracy": round(sc.direct_accuracy, 4),
            "frame_exact": asm.frame.exact if asm.frame else None, "heuristic_frame_as_good": frame_heuristic_same,
            "seconds_total": round(total, 2), "seconds": {"vision": round(t_vision, 2),
                                                           **{k: round(v, 2) for k, v in asm.timings.items()}}}


def missing(seed: int, drop: int) -> dict:
    """A 6 x 8 puzzle with a corner and ``drop - 1`` random other pieces removed, solved with the grid given."""
    out = OUT / f"missing_{drop}_{seed}"
    shutil.rmtree(out, ignore_errors=True)
    synth = make_synth(SynthConfig(cut=CutConfig(6, 8), scan=ScanConfig(px=150, per_sheet=24), seed=seed))
    synth.write(out, workers=2)
    pieces = list(extract_pieces(collect_inputs([str(out)])[0], workers=2).solution.pieces)
    rng = np.random.default_rng(seed)
    corner = next(p for p in pieces if p.kind == "corner")
    rest = [p for p in pieces if p.id != corner.id]
    keep = [rest[i] for i in sorted(rng.choice(len(rest), len(rest) - drop + 1, replace=False))]
    asm = assemble(keep, AssemblyConfig(rows=6, cols=8), workers=2)
    pz = score(asm.solution, synth.truth, truth_dir=out).puzzles[0]
    return {"seed": seed, "missing": drop, "present": len(keep), "in_right_cell": pz.correct_cells}


def strip(rows: int, cols: int, seed: int) -> dict:
    """A 1 x N or 2 x N puzzle from its scans to the score."""
    out = OUT / f"strip_{rows}x{cols}_{seed}"
    shutil.rmtree(out, ignore_errors=True)
    synth = make_synth(SynthConfig(cut=CutConfig(rows, cols), scan=ScanConfig(px=150, per_sheet=20), seed=seed))
    synth.write(out)
    pieces = list(extract_pieces(collect_inputs([str(out)])[0]).solution.pieces)
    if len(pieces) < 2:
        return {"grid": f"{rows}x{cols}", "seed": seed, "found": len(pieces), "perfect": False}
    asm = assemble(pieces, AssemblyConfig())
    sc = score(asm.solution, synth.truth, truth_dir=out)
    return {"grid": f"{rows}x{cols}", "seed": seed, "found": len(pieces), "perfect": sc.perfect,
            "complete": asm.complete, "neighbour_accuracy": round(sc.neighbour_accuracy, 4)}


def real(folder: str, extra: list[str], grid: tuple[int, int] | None, present: int | None) -> dict:
    out = OUT / ("real_" + folder.replace("/", "_"))
    t = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "jigsolve.cli", "solve", str(DATA / folder), "--out", str(out),
                           "--force", "--quiet", *extra], capture_output=True, text=True)
    secs = time.perf_counter() - t
    sol = json.loads((out / "solution.json").read_text()) if (out / "solution.json").exists() else {}
    pz = sol.get("puzzles", [{}])
    stats = sol.get("stats", {}).get("assembly", {})
    pieces = sol.get("pieces", [])
    found = {k: sum(p.get("kind") == k for p in pieces) for k in ("corner", "edge", "interior")}
    return {"exit": proc.returncode, "seconds": round(secs, 2), "pieces": len(pieces), "present": present,
            "found": found, "expected": expected_kinds(grid),
            "puzzle_grid": f"{grid[0]}x{grid[1]}" if grid else None,
            "grid": f"{pz[0].get('rows')}x{pz[0].get('cols')}" if pz and pz[0] else None,
            "placed": len(pz[0].get("placements", [])) if pz and pz[0] else 0,
            "clusters": [len(p.get("placements", [])) for p in pz[1:]] if pz else [],
            "impossible_matings": stats.get("impossible_matings"), "timings": stats.get("timings"),
            "picture_cue": stats.get("picture", {}).get("used"),
            "mutual_best_fraction": stats.get("mutual_best_fraction"),
            "messages": proc.stderr.strip().splitlines()[-3:], "solution_png": str(out / "solution.png")}


# template-cut (30, 50, 100 pieces) and --similar (48, 104) puzzles, pictured, on the real scans' boards
PICTURE_CASES = [(5, 6, {"template": True}), (5, 10, {"template": True}), (10, 10, {"template": True}),
                 (6, 8, {"similar": True}), (8, 13, {"similar": True})]


def picture_part(seeds: int) -> dict:
    """Every case of :data:`PICTURE_CASES` with two pictures on three boards, ``seeds`` seeds each."""
    runs = []
    for rows, cols, kw in PICTURE_CASES:
        for picture in ("astronaut", "coffee"):
            for background in ("black", "green", "white"):
                for seed in range(seeds):
                    r = synthetic(rows, cols, seed, px=150.0, picture=picture, background=background, **kw)
                    runs.append(r)
                    print(f"picture {rows}x{cols} {'template' if kw.get('template') else 'similar'} {picture} on "
                          f"{background} seed {seed}: found {r['found']} of {rows * cols}, perfect {r['perfect']}, "
                          f"complete {r['complete']}, neighbour {r['neighbour_accuracy']}, {r['seconds_total']} s",
                          flush=True)
    by: dict = {}
    for r in runs:
        key = f"{r['grid']} {'template' if r['template'] else 'similar'} {r['background']}"
        by.setdefault(key, [0, 0, 0])
        by[key][0] += r["perfect"]
        by[key][1] += 1
        by[key][2] += r["found"] == int(np.prod([int(v) for v in r["grid"].split("x")]))
    for key, (p, n, f) in by.items():
        print(f"picture {key}: {p} of {n} perfect, all pieces found in {f}", flush=True)
    wrong_exit_0 = sum(r["complete"] and not r["perfect"] for r in runs)
    return {"perfect": sum(r["perfect"] for r in runs), "runs": len(runs), "complete_but_wrong": wrong_exit_0,
            "exit_against_truth": exit_against_truth(runs),
            "by_case": {k: {"perfect": p, "runs": n, "all_found": f} for k, (p, n, f) in by.items()},
            "details": runs}


def lid_part(seeds: int) -> dict:
    """Plain white 8 x 13 puzzles on a white scanner lid (the pieces told from the lid by their cut edges),
    at 150 and 250 px, ``seeds`` seeds each."""
    runs = []
    for px in (150.0, 250.0):
        for seed in range(seeds):
            r = synthetic(8, 13, seed, px=px, background="white")
            runs.append(r)
            print(f"lid 8x13 {int(px)} px seed {seed}: found {r['found']} of 104, perfect {r['perfect']}, complete "
                  f"{r['complete']}, neighbour {r['neighbour_accuracy']}, {r['seconds_total']} s", flush=True)
    return {"perfect": sum(r["perfect"] for r in runs), "runs": len(runs),
            "all_found": sum(r["found"] == 104 for r in runs), "exit_against_truth": exit_against_truth(runs),
            "details": runs}


def _large_folder(rows: int, cols: int) -> Path:
    return OUT / f"synth_{rows}x{cols}_250_0_0"


def _write_large(rows: int, cols: int) -> None:
    """The large puzzle's scans written (in a process of its own: the generator's memory is not the solver's)."""
    out = _large_folder(rows, cols)
    shutil.rmtree(out, ignore_errors=True)
    make_synth(SynthConfig(cut=CutConfig(rows, cols), scan=ScanConfig(px=250, per_sheet=30), seed=0)).write(
        out, workers=2)


def _solve_large(rows: int, cols: int) -> dict:
    """The large puzzle solved from its scans and scored, with this process's peak memory and its largest
    worker's (run in a fresh process, so that the peak is the solver's alone)."""
    from jigsolve.model import read_solution

    out = _large_folder(rows, cols)
    t0 = time.perf_counter()
    res = extract_pieces(collect_inputs([str(out)])[0], workers=2)
    t_vision = time.perf_counter() - t0
    asm = assemble(list(res.solution.pieces), AssemblyConfig(), workers=2)
    total = time.perf_counter() - t0
    sc = score(asm.solution, read_solution(out / "ground_truth.json"), truth_dir=out)
    return {"grid": f"{rows}x{cols}", "found": len(res.solution.pieces), "complete": asm.complete,
            "perfect": sc.perfect, "neighbour_accuracy": round(sc.neighbour_accuracy, 4),
            "seconds_total": round(total, 2),
            "seconds": {"vision": round(t_vision, 2), **{k: round(v, 2) for k, v in asm.timings.items()}},
            "peak_memory": {"process_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024),
                            "largest_worker_mb": round(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
                                                       / 1024)}}


def _returning(queue, fn, args) -> None:
    queue.put(fn(*args))


def _in_fresh_process(fn, *args):
    """``fn(*args)`` in a new (spawned, not forked) process, which may start workers of its own: its result."""
    ctx = multiprocessing.get_context("spawn")
    queue = ctx.Queue()
    proc = ctx.Process(target=_returning, args=(queue, fn, args))
    proc.start()
    out = queue.get()
    proc.join()
    return out


def large_part(rows: int, cols: int) -> dict:
    """One synthetic ``rows`` x ``cols`` puzzle (250 px, seed 0) from its scans to the score: each stage's time
    and the peak resident memory of the solving process and of its largest worker (issue 22: 5000 pieces
    perfect, under 3 minutes, under 4 GB).  Generating and solving each run in a fresh process."""
    _in_fresh_process(_write_large, rows, cols)
    r = _in_fresh_process(_solve_large, rows, cols)
    peak = r["peak_memory"]
    goal = {"perfect": True, "seconds_total_under": 180, "peak_mb_under": 4096}
    met = (r["perfect"] and r["seconds_total"] < goal["seconds_total_under"]
           and max(peak.values()) < goal["peak_mb_under"])
    print(f"large {rows}x{cols}: perfect {r['perfect']}, complete {r['complete']}, {r['seconds_total']} s "
          f"{r['seconds']}, peak {peak} MB; goal met: {met}", flush=True)
    return {**r, "goal": goal, "goal_met": met}


def main() -> None:
    ap = argparse.ArgumentParser(description="solve benchmark")
    ap.add_argument("--part", default="all",
                    choices=["all", "synthetic", "missing", "real", "strips", "picture", "lid", "large"])
    ap.add_argument("--seeds104", type=int, default=20)
    ap.add_argument("--seeds1000", type=int, default=5)
    ap.add_argument("--extras", type=int, default=3, help="seeds for --similar and 100 px")
    ap.add_argument("--picture-seeds", type=int, default=3, help="seeds per case of --part picture")
    ap.add_argument("--large-rows", type=int, default=50, help="--part large: rows (default: %(default)s)")
    ap.add_argument("--large-cols", type=int, default=100, help="--part large: columns (default: %(default)s)")
    ap.add_argument("--sets", choices=["solved", "all"], default="all",
                    help="real sets: those solved before issue 19 (quick), or every folder")
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    report: dict = {"benchmark": "solve"}
    if args.part in ("all", "synthetic"):
        for name, rows, cols, n, kw in [("104", 8, 13, args.seeds104, {}), ("similar_104", 8, 13, args.extras,
                                        {"similar": True}), ("100px_104", 8, 13, args.extras, {"px": 100.0}),
                                        ("1000", 25, 40, args.seeds1000, {})]:
            if n == 0:
                continue
            runs = []
            for seed in range(n):
                r = synthetic(rows, cols, seed, **kw)
                runs.append(r)
                print(f"{name} seed {seed}: perfect {r['perfect']}, neighbour {r['neighbour_accuracy']}, "
                      f"{r['seconds_total']} s {r['seconds']}", flush=True)
            report[name] = {"perfect": sum(r["perfect"] for r in runs), "runs": len(runs),
                            "mean_neighbour_accuracy": round(float(np.mean([r["neighbour_accuracy"]
                                                                            for r in runs])), 4),
                            "heuristic_frame_as_good": sum(bool(r["heuristic_frame_as_good"]) for r in runs),
                            "max_seconds": max(r["seconds_total"] for r in runs),
                            "exit_against_truth": exit_against_truth(runs), "details": runs}
            print(f"{name}: {report[name]['perfect']} of {len(runs)} perfect", flush=True)
    if args.part in ("all", "missing"):
        report["missing"] = []
        for drop in (1, 4, 8, 15):
            for seed in (1, 2, 3):
                r = missing(seed, drop)
                report["missing"].append(r)
                print(f"6 x 8 with {drop} missing, seed {seed}: {r['in_right_cell']} of {r['present']} present "
                      "pieces in their cells", flush=True)
    if args.part in ("all", "strips"):
        runs = [strip(rows, n, seed) for rows in (1, 2) for n in range(2, 11) for seed in range(3)]
        for r in runs:
            if not r["perfect"]:
                print(f"strip {r}", flush=True)
        report["strips"] = {"perfect": sum(r["perfect"] for r in runs), "runs": len(runs),
                            "exit_0": sum(bool(r.get("complete")) for r in runs),
                            "exit_against_truth": exit_against_truth(runs), "details": runs}
        print(f"strips 1 x N and 2 x N, N = 2..10, 3 seeds: {report['strips']['perfect']} of {len(runs)} perfect, "
              f"{report['strips']['exit_0']} complete", flush=True)
    if args.part in ("all", "picture"):
        report["picture"] = picture_part(args.picture_seeds)
    if args.part in ("all", "lid"):
        report["lid"] = lid_part(args.extras)
        print(f"lid: {report['lid']['perfect']} of {report['lid']['runs']} perfect, all pieces found in "
              f"{report['lid']['all_found']}", flush=True)
    if args.part == "large":   # not in "all": 10 minutes and 1.3 GB of scans
        report["large"] = large_part(args.large_rows, args.large_cols)
    if args.part in ("all", "real"):
        report["real"] = {}
        if not DATA.is_dir():
            sys.exit(f"solve.py: the real scans are missing: {DATA} (see the brief's Data section)")
        for folder, (extra, grid, present) in REAL.items():
            if args.sets == "solved" and folder not in SOLVED:
                continue
            r = real(folder, extra, grid, present)
            report["real"][folder] = r
            f, e = r["found"], r["expected"] or {}
            print(f"real {folder}: found {r['pieces']} of {present or '?'} (corner/edge/interior "
                  f"{f['corner']}/{f['edge']}/{f['interior']}, whole grid {r['puzzle_grid'] or '?'}: "
                  f"{e.get('corner', '?')}/{e.get('edge', '?')}/{e.get('interior', '?')}); "
                  f"exit {r['exit']}, {r['placed']} placed of {r['pieces']} in {r['grid']}"
                  + (f" and {r['clusters']} in further clusters" if r["clusters"] else "") + ", "
                  f"{r['impossible_matings']} impossible matings, picture cue {r['picture_cue']} (mutual best "
                  f"{r['mutual_best_fraction']}), {r['seconds']} s", flush=True)
    synthetic_runs = [r for key, part in report.items() if isinstance(part, dict) and key != "real"
                      for r in part.get("details", [])]
    if synthetic_runs:
        report["exit_against_truth"] = exit_against_truth(synthetic_runs)
        print(f"exit code against the truth over {len(synthetic_runs)} synthetic runs: "
              f"{report['exit_against_truth']}", flush=True)
    print(json.dumps(report))


if __name__ == "__main__":
    main()
