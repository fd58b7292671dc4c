"""Several puzzles mixed in one input (issue 21): synthetic with ground truth, real against each puzzle alone.

    .venv/bin/python benchmarks/mixed.py [--part synthetic|real|all] [--seeds2 10 --seeds3 5]

synthetic: two 8 x 13 puzzles mixed (`jigsolve generate --puzzles 2`), and three of different sizes (6 x 8,
8 x 13, 12 x 12: `--grids`), each perfect or not.  real: ../shared/data folders given together to one
`jigsolve solve` (horses + the toystory backs also with `--grids 8x13,6x8`, the backs' frame being short of
pieces); each puzzle found is compared, adjacency by adjacency, with the same pieces' solution when the folder
is solved alone (same code, same options).  Outputs in bench-out/mixed/ (git-ignored).
Ends with one JSON line.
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

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
OUT = ROOT / "bench-out" / "mixed"
# (folders given together, extra options): each folder also solved alone with the options of benchmarks/solve.py
REAL = [(["toystory-48", "starwars-48", "bluesclues-24/puzzle1_1.jpg"], []),
        (["horses-numbered-104", "toystory-back-48"], ["--back"]),
        (["horses-numbered-104", "toystory-back-48"], ["--back", "--grids", "8x13,6x8"])]
ALONE = {"toystory-48": [], "starwars-48": [], "bluesclues-24/puzzle1_1.jpg": [], "horses-numbered-104": ["--back"],
         "toystory-back-48": ["--back", "--rows", "6", "--cols", "8"]}


def _solve(inputs: list[str], out: Path, extra: list[str]) -> tuple[int, float, dict]:
    t = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "jigsolve.cli", "solve", *inputs, "--out", str(out), "--force",
                           "--quiet", *extra], capture_output=True, text=True)
    secs = time.perf_counter() - t
    sol = json.loads((out / "solution.json").read_text()) if (out / "solution.json").exists() else {}
    return proc.returncode, round(secs, 2), sol


def synthetic(seed: int, generate: list[str], name: str) -> dict:
    folder = OUT / f"{name}_{seed}"
    shutil.rmtree(folder, ignore_errors=True)
    subprocess.run([sys.executable, "-m", "jigsolve.cli", "generate", "--out", str(folder), "--seed", str(seed),
                    "--quiet", *generate], check=True, capture_output=True)
    code, secs, sol = _solve([str(folder)], folder / "solved", [])
    proc = subprocess.run([sys.executable, "-m", "jigsolve.cli", "score", str(folder / "solved" / "solution.json"),
                           str(folder / "ground_truth.json"), "--json"], capture_output=True, text=True)
    sc = json.loads(proc.stdout) if proc.stdout.strip() else {}
    stats = sol.get("stats", {}).get("assembly", {})
    return {"seed": seed, "exit": code, "seconds": secs, "perfect": bool(sc.get("perfect")),
            "neighbour_accuracy": sc.get("neighbour_accuracy"),
            "grids": [f"{p['rows']}x{p['cols']}" for p in sol.get("puzzles", [])],
            "frames_seconds": stats.get("timings", {}).get("frames"), "messages": stats.get("mixed")}


def _pairs(puzzle: dict, key: dict) -> set:
    """The puzzle's adjacent pairs of pieces, as the keys (source, rounded centroid) of their pieces."""
    at = {(pl["row"], pl["col"]): pl["piece"] for pl in puzzle["placements"]}
    out = set()
    for (r, c), p in at.items():
        for q in (at.get((r, c + 1)), at.get((r + 1, c))):
            if q is not None:
                out.add(frozenset((key[p], key[q])))
    return out


def _keys(sol: dict) -> dict:
    """Piece id -> (source, centroid rounded to 4 px): the same piece in two solutions of the same scans."""
    return {p["id"]: (p["source"], tuple(np.round(np.asarray(p["centroid"], float) / 4).astype(int)))
            for p in sol.get("pieces", [])}


def real(folders: list[str], extra: list[str]) -> dict:
    name = "+".join(f.replace("/", "_") for f in folders) + ("_grids" if "--grids" in extra else "")
    code, secs, mixed = _solve([str(DATA / f) for f in folders], OUT / f"real_{name}", extra)
    mkeys = _keys(mixed)
    found = [_pairs(pz, mkeys) for pz in mixed.get("puzzles", [])]
    per = {}
    for f in folders:
        a_code, _, alone = _solve([str(DATA / f)], OUT / f"alone_{f.replace('/', '_')}", ALONE[f])
        if not alone.get("puzzles"):
            per[f] = {"alone_exit": a_code, "alone_placed": 0}
            continue
        a_pairs = _pairs(alone["puzzles"][0], _keys(alone))
        best = max(range(len(found)), key=lambda k: len(found[k] & a_pairs), default=None)
        same = len(found[best] & a_pairs) if best is not None else 0
        placed = len(mixed["puzzles"][best]["placements"]) if best is not None else 0
        per[f] = {"alone_exit": a_code, "alone_placed": len(alone["puzzles"][0]["placements"]),
                  "alone_pairs": len(a_pairs), "mixed_puzzle": best, "mixed_placed": placed,
                  "mixed_pairs": len(found[best]) if best is not None else 0, "same_pairs": same,
                  "mixed_pairs_not_alone": len(found[best] - a_pairs) if best is not None else 0}
    stats = mixed.get("stats", {}).get("assembly", {})
    return {"exit": code, "seconds": secs, "pieces": len(mixed.get("pieces", [])),
            "puzzles": [f"{p['rows']}x{p['cols']}:{len(p['placements'])}" for p in mixed.get("puzzles", [])],
            "frames": (stats.get("mixed") or {}).get("frames"), "per_folder": per}


def main() -> None:
    ap = argparse.ArgumentParser(description="mixed puzzles benchmark")
    ap.add_argument("--part", choices=["all", "synthetic", "real"], default="all")
    ap.add_argument("--seeds2", type=int, default=10, help="seeds of two 8 x 13 puzzles mixed")
    ap.add_argument("--seeds3", type=int, default=5, help="seeds of 6 x 8, 8 x 13 and 12 x 12 mixed")
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    report: dict = {"benchmark": "mixed"}
    if args.part in ("all", "synthetic"):
        for name, n, gen in (("two_8x13", args.seeds2, ["--rows", "8", "--cols", "13", "--puzzles", "2"]),
                             ("three_sizes", args.seeds3, ["--grids", "6x8,8x13,12x12"])):
            runs = []
            for seed in range(n):
                runs.append(synthetic(seed, gen, name))
                print(f"{name} seed {seed}: {runs[-1]}", flush=True)
            report[name] = {"perfect": sum(r["perfect"] for r in runs), "exit_0": sum(r["exit"] == 0 for r in runs),
                            "runs": len(runs), "max_seconds": max((r["seconds"] for r in runs), default=None),
                            "details": runs}
            print(f"{name}: {report[name]['perfect']} of {len(runs)} perfect", flush=True)
    if args.part in ("all", "real"):
        if not DATA.is_dir():
            sys.exit(f"mixed.py: the real scans are missing: {DATA} (see the brief's Data section)")
        report["real"] = {}
        for folders, extra in REAL:
            r = real(folders, extra)
            report["real"][" ".join(["+".join(folders), *extra])] = r
            print(f"real {' + '.join(folders)}: {r}", flush=True)
    print(json.dumps(report))


if __name__ == "__main__":
    main()
