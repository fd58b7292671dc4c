"""Frame-free assembly benchmark (issue 20): fragments, partial sets, complete puzzles, real scans without a frame.

    .venv/bin/python benchmarks/fragments.py --part synthetic [--seeds 10]  # 25 x 40 fragments, half an 8 x 13
    .venv/bin/python benchmarks/fragments.py --part complete [--seeds 20]   # 8 x 13 both ways, and the 1000s
    .venv/bin/python benchmarks/fragments.py --part real                    # blue-9 (x3), angrybirds-back-crops
    .venv/bin/python benchmarks/fragments.py --part same                    # real sets solved whole, --no-frame

Synthetic fragments are connected random regions (9, 30, 100 pieces) of a 25 x 40 puzzle's interior and random
halves of an 8 x 13; each is assembled with the frame-free assembler alone and scored adjacency by adjacency
(``jigsolve.score.score_fragments``).  Outputs go to bench-out/fragments/ (git-ignored).  Ends with one JSON line.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from jigsolve.assemble import AssemblyConfig, assemble
from jigsolve.model import Solution, solution_from_dict
from jigsolve.score import match_pieces, score, score_by_cells, score_fragments
from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
from jigsolve.vision import collect_inputs, extract_pieces

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
OUT = ROOT / "bench-out" / "fragments"
FREE = AssemblyConfig(frame_free="on")
VISION_SECONDS: dict[str, float] = {}   # folder -> the vision stage's time on it
# angrybirds-back-crops: the number written on each back, as read from the scans
NUMBERS = ROOT / "tests" / "data" / "angrybirds_back_numbers.json"


def pieces_of(rows: int, cols: int, seed: int):
    """A synthetic puzzle written and read back by the vision stage: (pieces, truth, folder)."""
    out = OUT / f"synth_{rows}x{cols}_{seed}"
    shutil.rmtree(out, ignore_errors=True)
    synth = make_synth(SynthConfig(cut=CutConfig(rows, cols), scan=ScanConfig(px=250.0, per_sheet=30), seed=seed))
    synth.write(out, workers=2)
    t0 = time.perf_counter()
    res = extract_pieces(collect_inputs([str(out)])[0], workers=2)
    VISION_SECONDS[out.name] = round(time.perf_counter() - t0, 2)
    return list(res.solution.pieces), synth.truth, out


def truth_cells(pieces, truth, folder: Path) -> dict[int, tuple[int, int]]:
    """Vision piece id -> its true (row, col)."""
    match = match_pieces(Solution((), tuple(pieces)), truth, folder, folder)
    cell = {pl.piece: (pl.row, pl.col) for pl in truth.puzzles[0].placements}
    return {p: cell[t] for p, t in match.items()}


def region(rows: int, cols: int, size: int, rng) -> set[tuple[int, int]]:
    """A connected random region of ``size`` interior cells (no frame cell)."""
    start = (int(rng.integers(1, rows - 1)), int(rng.integers(1, cols - 1)))
    cells, frontier = {start}, [start]
    while len(cells) < size:
        r, c = frontier[int(rng.integers(len(frontier)))]
        dr, dc = ((0, 1), (1, 0), (0, -1), (-1, 0))[int(rng.integers(4))]
        n = (r + dr, c + dc)
        if 1 <= n[0] < rows - 1 and 1 <= n[1] < cols - 1 and n not in cells:
            cells.add(n)
            frontier.append(n)
    return cells


def fragment_run(pieces, truth, folder, keep: set[int]) -> dict:
    subset = [p for p in pieces if p.id in keep]
    t0 = time.perf_counter()
    asm = assemble(subset, FREE, workers=2)
    fs = score_fragments(asm.solution, truth, solution_dir=folder, truth_dir=folder)
    return {"pieces": len(subset), "clusters": [len(pz.placements) for pz in asm.solution.puzzles],
            "true_adjacencies": fs.true_adjacencies, "found": fs.found, "made": fs.made, "wrong": fs.wrong,
            "seconds": round(time.perf_counter() - t0, 2)}


def summarise(runs: list[dict]) -> dict:
    true, found = sum(r["true_adjacencies"] for r in runs), sum(r["found"] for r in runs)
    made, wrong = sum(r["made"] for r in runs), sum(r["wrong"] for r in runs)
    return {"runs": len(runs), "found_fraction": round(found / true, 4) if true else 1.0,
            "wrong_fraction": round(wrong / made, 4) if made else 0.0, "wrong": wrong,
            "all_found": sum(r["found"] == r["true_adjacencies"] for r in runs),
            "one_cluster": sum(len(r["clusters"]) == 1 for r in runs)}


def part_synthetic(seeds: int) -> dict:
    report: dict = {}
    runs: dict[str, list] = {"fragment_9": [], "fragment_30": [], "fragment_100": [], "half_8x13": []}
    for seed in range(seeds):
        pieces, truth, folder = pieces_of(25, 40, seed)
        cells = truth_cells(pieces, truth, folder)
        rng = np.random.default_rng(seed)
        for size in (9, 30, 100):
            want = region(25, 40, size, rng)
            r = fragment_run(pieces, truth, folder, {p for p, c in cells.items() if c in want})
            runs[f"fragment_{size}"].append(r)
            print(f"seed {seed} fragment {size}: {r}", flush=True)
        pieces, truth, folder = pieces_of(8, 13, 100 + seed)
        keep = set(rng.choice([p.id for p in pieces], len(pieces) // 2, replace=False).tolist())
        r = fragment_run(pieces, truth, folder, keep)
        runs["half_8x13"].append(r)
        print(f"seed {seed} half of 8 x 13: {r}", flush=True)
    for name, rs in runs.items():
        report[name] = {**summarise(rs), "details": rs}
        print(name, {k: v for k, v in report[name].items() if k != "details"}, flush=True)
    return report


def both_ways(pieces, truth, folder) -> dict:
    out = {}
    for name, cfg in (("frame", AssemblyConfig()), ("frame_free", FREE)):
        t0 = time.perf_counter()
        asm = assemble(pieces, cfg, workers=2)
        secs = time.perf_counter() - t0
        sc = score(asm.solution, truth, solution_dir=folder, truth_dir=folder)
        out[name] = {"perfect": sc.perfect, "neighbour_accuracy": round(sc.neighbour_accuracy, 4),
                     "clusters": [len(pz.placements) for pz in asm.solution.puzzles], "seconds": round(secs, 2),
                     "complete": asm.complete}
    return out


def part_complete(seeds: int, seeds1000: int) -> dict:
    report: dict = {}
    for name, rows, cols, n, base in (("104", 8, 13, seeds, 0), ("1000", 25, 40, seeds1000, 0)):
        if n == 0:
            continue
        runs = []
        for seed in range(base, base + n):
            pieces, truth, folder = pieces_of(rows, cols, seed)
            r = {**both_ways(pieces, truth, folder), "vision_seconds": VISION_SECONDS[folder.name]}
            runs.append(r)
            print(f"{name} seed {seed}: {r}", flush=True)
        report[name] = {"runs": len(runs), "frame_perfect": sum(r["frame"]["perfect"] for r in runs),
                        "frame_free_perfect": sum(r["frame_free"]["perfect"] for r in runs),
                        "frame_free_max_seconds": max(r["frame_free"]["seconds"] for r in runs),
                        "frame_max_seconds": max(r["frame"]["seconds"] for r in runs), "details": runs}
        print(name, {k: v for k, v in report[name].items() if k != "details"}, flush=True)
    return report


def solve_cli(folder: str, *extra: str, tag: str = "") -> dict:
    out = OUT / ("real_" + folder.replace("/", "_") + tag)
    proc = subprocess.run([sys.executable, "-m", "jigsolve.cli", "solve", str(DATA / folder), "--out", str(out),
                           "--force", "--quiet", *extra], capture_output=True, text=True)
    sol = json.loads((out / "solution.json").read_text()) if (out / "solution.json").exists() else {}
    return {"exit": proc.returncode, "solution": sol, "stderr": proc.stderr.strip().splitlines()[-3:]}


def blue9(folder: str) -> dict:
    """One 3 x 3 cluster laid out as on the scan: columns left to right and rows top to bottom there."""
    r = solve_cli(folder)
    sol = r["solution"]
    centre = {p["id"]: p["centroid"] for p in sol.get("pieces", [])}
    pzs = sol.get("puzzles", [])
    as_scan = False
    if len(pzs) == 1 and len(pzs[0]["placements"]) == 9 and (pzs[0]["rows"], pzs[0]["cols"]) == (3, 3):
        pl = pzs[0]["placements"]
        by_col = sorted(pl, key=lambda q: centre[q["piece"]][0])
        by_row = sorted(pl, key=lambda q: centre[q["piece"]][1])
        as_scan = ([q["col"] for q in by_col] == [0] * 3 + [1] * 3 + [2] * 3
                   and [q["row"] for q in by_row] == [0] * 3 + [1] * 3 + [2] * 3)
    return {"exit": r["exit"], "clusters": [len(p["placements"]) for p in pzs],
            "grids": [f"{p['rows']}x{p['cols']}" for p in pzs], "as_on_the_scan": as_scan, "stderr": r["stderr"]}


def numbers_of(sol: Solution, table: dict) -> dict[int, int]:
    """Each piece's handwritten number: the nearest entry of ``table`` on the same scan."""
    out = {}
    for p in sol.pieces:
        name = Path(p.source).name
        near = min(table["pieces"], key=lambda e: (e["file"] != name, np.hypot(*np.subtract(e["centroid"],
                                                                                           p.centroid))))
        out[p.id] = near["number"]
    return out


def angrybirds() -> dict:
    """Clusters against the numbers on the backs (tests/data/angrybirds_back_numbers.json)."""
    r = solve_cli("angrybirds-back-crops", "--back")
    table = json.loads(NUMBERS.read_text())
    sol = solution_from_dict(r["solution"])
    number = numbers_of(sol, table)
    cols = table["grid"][1]
    fs = score_by_cells(sol, {p: (0, (n - 1) // cols, (n - 1) % cols) for p, n in number.items()},
                        allow_mirror=True)
    return {"exit": r["exit"], "clusters": [[number[q.piece] for q in pz.placements] for pz in sol.puzzles],
            "numbers_present": sorted(set(number.values())), "true_adjacencies": fs.true_adjacencies,
            "found": fs.found, "made": fs.made, "wrong": fs.wrong, "stderr": r["stderr"]}


# the real sets solved whole by the frame path, with the arguments they are solved with
SOLVED_WHOLE = {"toystory-48": [], "starwars-48": [], "starwars-48-green": [], "bluesclues-24/puzzle1_1.jpg": [],
                "bluesclues-24/puzzle1_2.jpg": [], "horses-numbered-104": ["--back"],
                "tart-324": ["--rows", "18", "--cols", "18"]}


def same_as_frame(folder: str, extra: list[str]) -> dict:
    """The set solved by the frame path and with --no-frame: the frame path's adjacencies the clusters keep."""
    framed, free = solve_cli(folder, *extra, tag="_frame"), solve_cli(folder, *extra, "--no-frame", tag="_free")
    fs = score_fragments(solution_from_dict(free["solution"]), solution_from_dict(framed["solution"]),
                         allow_mirror="--back" in extra)
    return {"frame_exit": framed["exit"], "free_exit": free["exit"],
            "clusters": [len(p["placements"]) for p in free["solution"].get("puzzles", [])],
            "frame_adjacencies": fs.true_adjacencies, "kept": fs.found, "made": fs.made, "differ": fs.wrong}


def main() -> None:
    ap = argparse.ArgumentParser(description="frame-free assembly benchmark")
    ap.add_argument("--part", choices=["all", "synthetic", "complete", "real", "same"], default="all")
    ap.add_argument("--seeds", type=int, default=10, help="seeds of the fragment sets (synthetic) or 8 x 13s")
    ap.add_argument("--seeds1000", type=int, default=2, help="1000-piece puzzles solved both ways (complete)")
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    report: dict = {"benchmark": "fragments"}
    if args.part in ("all", "synthetic"):
        report["synthetic"] = part_synthetic(args.seeds)
    if args.part in ("all", "complete"):
        report["complete"] = part_complete(20 if args.part == "all" else args.seeds, args.seeds1000)
    if args.part in ("all", "real"):
        if not DATA.is_dir():
            sys.exit(f"fragments.py: the real scans are missing: {DATA} (see the brief's Data section)")
        report["real"] = {f: blue9(f) for f in ("blue-9-300dpi", "blue-9-600dpi", "blue-9-blackbg")}
        report["real"]["angrybirds-back-crops"] = angrybirds()
        for k, v in report["real"].items():
            print(k, v, flush=True)
    if args.part in ("all", "same"):
        if not DATA.is_dir():
            sys.exit(f"fragments.py: the real scans are missing: {DATA} (see the brief's Data section)")
        report["same"] = {}
        for folder, extra in SOLVED_WHOLE.items():
            report["same"][folder] = same_as_frame(folder, extra)
            print(folder, report["same"][folder], flush=True)
    print(json.dumps(report))


if __name__ == "__main__":
    main()
