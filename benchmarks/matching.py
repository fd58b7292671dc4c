"""Local matching benchmark: quality of the side scores and speed of the all-pairs structure.

    .venv/bin/python benchmarks/matching.py --pieces 1000          # quality and speed at 1000 pieces
    .venv/bin/python benchmarks/matching.py --pieces 100 --extras   # plus --similar, 100 px, slack, growth

Quality uses sides found by the vision stage in simulated scans (default noise, 250 px a piece); the true mate
of every side comes from the ground truth.  Growth of time from 100 to 5000 pieces uses the exact cut's sides
(matching time depends only on the number of sides).  Ends with one JSON line with at least pieces,
pairs_scored, seconds, rank1, top5.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import pickle
import shutil
import time
from pathlib import Path

import numpy as np

from jigsolve.match import MatchConfig, all_pairs
from jigsolve.model import Piece, Side, Solution
from jigsolve.score import match_pieces
from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
from jigsolve.vision import collect_inputs, extract_pieces
from jigsolve.vision.contour import resample_open

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "bench-out" / "matching"


def grid_for(pieces: int) -> tuple[int, int]:
    rows = max(2, round(math.sqrt(pieces / 1.6)))
    return rows, max(2, round(pieces / rows))


def scanned_pieces(rows: int, cols: int, px: float, similar: bool, seed: int):
    """Vision pieces of a simulated scan set and, for each of their sides, the true mate (cached)."""
    key = OUT / f"set_{rows}x{cols}_{int(px)}_{int(similar)}_{seed}"
    cache = key.with_suffix(".pkl")
    if cache.exists():
        return pickle.loads(cache.read_bytes())
    shutil.rmtree(key, ignore_errors=True)
    synth = make_synth(SynthConfig(cut=CutConfig(rows, cols, similar=similar), scan=ScanConfig(px=px, per_sheet=30),
                                   seed=seed))
    synth.write(key, workers=os.cpu_count() or 1)
    res = extract_pieces(collect_inputs([str(key)])[0], workers=os.cpu_count() or 1)
    pieces = list(res.solution.pieces)
    match = match_pieces(Solution((), tuple(pieces)), synth.truth, truth_dir=key)
    cell = {pl.piece: (pl.row, pl.col) for pl in synth.truth.puzzles[0].placements}
    transform = {pl.piece: pl.transform for pl in synth.truth.puzzles[0].placements}
    # A side's true mate: the side of the neighbouring piece whose midpoint lands on it in the picture.
    mids = []
    for p in pieces:
        T = transform[match[p.id]]
        for k, s in enumerate(p.sides):
            m = s.points[len(s.points) // 2] + p.centroid
            mids.append((p.id, k, s.kind, T[:, :2] @ m + T[:, 2]))
    pts = np.array([m[3] for m in mids])
    mate = {}
    for i, (pid, k, kind, _) in enumerate(mids):
        if kind == "flat":
            continue
        d = np.linalg.norm(pts - pts[i], axis=1)
        d[i] = np.inf
        j = int(np.argmin(d))
        if d[j] < 0.1 * px and mids[j][2] != kind and mids[j][2] != "flat":
            mate[(pid, k)] = (mids[j][0], mids[j][1])
    out = (pieces, mate, len(synth.truth.pieces), sum(1 for _ in cell))
    cache.write_bytes(pickle.dumps(out))
    return out


def ranks(cand, mate: dict) -> np.ndarray:
    """Rank of each side's true mate among all its scored candidates (1 = best); a large number when the
    pre-filters removed it."""
    t = cand.table
    index = {(int(p), int(s)): i for i, (p, s) in enumerate(zip(t.piece, t.side))}
    tab_pos = {int(i): r for r, i in enumerate(cand.tab_ids)}
    blank_pos = {int(i): c for c, i in enumerate(cand.blank_ids)}
    out = []
    for a, b in mate.items():
        i, j = index[a], index[b]
        if t.is_tab[i]:
            row = cand.dense[tab_pos[i]]
            s = row[blank_pos[j]]
        else:
            row = cand.dense[:, blank_pos[i]]
            s = row[tab_pos[j]]
        out.append(int((row < s).sum()) + 1 if np.isfinite(s) else 10 ** 9)
    return np.array(out)


def quality(rows, cols, px=250.0, similar=False, slack=0, seed=1) -> dict:
    pieces, mate, _, _ = scanned_pieces(rows, cols, px, similar, seed)
    cfg = MatchConfig(slack=slack, dense_limit=10 ** 6)
    t = time.perf_counter()
    cand = all_pairs(pieces, cfg, workers=os.cpu_count() or 1)
    secs = time.perf_counter() - t
    r = ranks(cand, mate)
    return {"pieces": len(pieces), "sides_with_mate": len(r), "pairs_total": cand.pairs_total,
            "pairs_scored": cand.pairs_scored, "prefilter_removed": cand.pairs_total - cand.pairs_scored,
            "true_mates_removed_by_prefilter": int((r >= 10 ** 9).sum()),
            "rank1": round(float((r == 1).mean()), 5), "top5": round(float((r <= 5).mean()), 5),
            "worst_rank": int(r.max()), "seconds": round(secs, 3)}


def cut_pieces(rows: int, cols: int, px: float = 250.0, samples: int = 64, seed: int = 0) -> list[Piece]:
    """Pieces whose sides are the exact cut, each turned at random (for timing only)."""
    synth = make_synth(SynthConfig(cut=CutConfig(rows, cols), scan=ScanConfig(px=px), seed=seed))
    cut = synth.cuts[0]
    rng = np.random.default_rng(seed)
    out = []
    for pid, (r, c) in enumerate(cut.cells):
        th = rng.uniform(0, 2 * np.pi)
        R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        centre = cut.piece_corners(r, c).mean(axis=0) * px
        sides = tuple(Side(k, points=(resample_open(s * px, samples) - centre) @ R.T, arclength=1.0)
                      for s, k in zip(cut.piece_sides(r, c, 200), cut.side_kinds(r, c)))
        out.append(Piece(id=pid, source="cut", centroid=(0.0, 0.0), corners=np.zeros((4, 2)), sides=sides))
    return out


def growth(sizes: list[int], workers: int) -> list[dict]:
    out = []
    for n in sizes:
        pieces = cut_pieces(*grid_for(n))
        t = time.perf_counter()
        cand = all_pairs(pieces, MatchConfig(), workers=workers)
        secs = time.perf_counter() - t
        out.append({"pieces": len(pieces), "pairs_total": cand.pairs_total, "pairs_scored": cand.pairs_scored,
                    "seconds": round(secs, 3), "pairs_per_second": round(cand.pairs_total / secs)})
        print(f"  {len(pieces)} pieces: {cand.pairs_total} tab x blank pairs ({cand.pairs_scored} past the "
              f"pre-filters) in {secs:.2f} s, {cand.pairs_total / secs:.3g} pairs/s")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description="matching benchmark")
    ap.add_argument("--pieces", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--extras", action="store_true", help="also --similar, 100 px, slack comparison and growth")
    ap.add_argument("--growth", default="100,500,1000,2000,5000")
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    rows, cols = grid_for(args.pieces)
    main_q = quality(rows, cols, seed=args.seed)
    print(f"{rows} x {cols} = {main_q['pieces']} pieces, 250 px, default noise: true mate best for "
          f"{100 * main_q['rank1']:.2f} % of {main_q['sides_with_mate']} sides, in the top 5 for "
          f"{100 * main_q['top5']:.2f} %; {main_q['pairs_scored']} of {main_q['pairs_total']} tab x blank pairs "
          f"scored after the pre-filters ({main_q['true_mates_removed_by_prefilter']} true mates removed) "
          f"in {main_q['seconds']:.2f} s")
    report = {"benchmark": "matching", "pieces": main_q["pieces"], "pairs_scored": main_q["pairs_scored"],
              "pairs_total": main_q["pairs_total"], "seconds": main_q["seconds"], "rank1": main_q["rank1"],
              "top5": main_q["top5"], "default": main_q}
    if args.extras:
        small = grid_for(min(args.pieces, 300))
        for name, kw in [("similar", {"similar": True}), ("100px", {"px": 100.0})]:
            q = quality(*small, seed=args.seed, **kw)
            report[name] = q
            print(f"{name}: rank1 {100 * q['rank1']:.2f} %, top5 {100 * q['top5']:.2f} %, worst rank "
                  f"{q['worst_rank']}, true mates removed by the pre-filters {q['true_mates_removed_by_prefilter']}")
        report["slack"] = {}
        for slack in (0, 1, 2, 4):
            q = quality(rows, cols, seed=args.seed, slack=slack)
            report["slack"][slack] = {"rank1": q["rank1"], "top5": q["top5"]}
            print(f"slack {slack}: rank1 {100 * q['rank1']:.2f} %, top5 {100 * q['top5']:.2f} %")
        print("time against size (exact cut sides, 64 samples, pre-filters on):")
        report["growth"] = growth([int(x) for x in args.growth.split(",")], os.cpu_count() or 1)
    print(json.dumps(report))


if __name__ == "__main__":
    main()
