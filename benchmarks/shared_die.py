"""owl-300 judged against feather-300: two puzzles cut by one die.

    .venv/bin/python benchmarks/shared_die.py [--reference DIR] [--solution DIR]

owl-300 has no box photo and no numbers on its pieces, but its pieces have the shapes of feather-300's (the
same maker's 15 x 20 die): each owl piece is paired with the feather piece whose four sides' profiles (each
side's samples across and along its chord) are nearest, over the four turns, by one assignment over all
pieces.  Where feather-300's solution is right (it is, by eye), two owl pieces belong side by side where
their feather partners lie side by side.  The script reads two solution.json (by default those of
``benchmarks/solve.py --part real``) and prints how many of owl-300's placed neighbours agree, with how
clear the pairing is (the pairs that are their piece's nearest, the median ratio of second-nearest to nearest).
Ends with one JSON line.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import linear_sum_assignment

from jigsolve.model import read_solution

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "bench-out" / "solve"


def profiles(pieces) -> np.ndarray:
    """(n, 4, 2 m) each side's samples across and along its chord, px: a shape that turning leaves alone."""
    out = []
    for p in pieces:
        rows = []
        for s in p.sides:
            pts = np.asarray(s.points, float)
            chord = pts[-1] - pts[0]
            u = chord / np.linalg.norm(chord)
            rel = pts - pts[0]
            rows.append(np.r_[rel @ np.array([-u[1], u[0]]), rel @ u])
        out.append(rows)
    return np.array(out)


def pairing(a, b) -> tuple[dict, dict]:
    """Each piece of ``a`` paired with one of ``b`` (the least total profile distance over the four turns)."""
    pa, pb = profiles(a), profiles(b)
    cost = np.min([((pa[:, None] - np.roll(pb, -k, axis=1)[None]) ** 2).sum(axis=(2, 3)) for k in range(4)], axis=0)
    rows, cols = linear_sum_assignment(cost)
    ranked = np.sort(cost, axis=1)
    clarity = {"nearest": round(float(np.mean(cost[rows].argmin(axis=1) == cols)), 4),
               "second_over_nearest": round(float(np.median(ranked[:, 1] / np.maximum(ranked[:, 0], 1e-9))), 2)}
    return {a[i].id: b[j].id for i, j in zip(rows, cols)}, clarity


def neighbours(solution) -> set[frozenset]:
    """The pairs of pieces in side-by-side cells of the solution's first puzzle."""
    cells = {(pl.row, pl.col): pl.piece for pl in solution.puzzles[0].placements}
    return {frozenset((p, cells[(r + dr, c + dc)])) for (r, c), p in cells.items()
            for dr, dc in ((0, 1), (1, 0)) if (r + dr, c + dc) in cells}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--reference", default=str(OUT / "real_feather-300"), help="feather-300's output folder")
    ap.add_argument("--solution", default=str(OUT / "real_owl-300"), help="owl-300's output folder")
    args = ap.parse_args()
    try:
        ref, sol = (read_solution(Path(d) / "solution.json") for d in (args.reference, args.solution))
    except (OSError, ValueError) as e:
        print(f"shared_die: {e} (run benchmarks/solve.py --part real first, or give the folders)", file=sys.stderr)
        return 2
    if not ref.puzzles or not sol.puzzles:
        print("shared_die: a solution without a puzzle", file=sys.stderr)
        return 2
    to_ref, clarity = pairing(list(sol.pieces), list(ref.pieces))
    truth = {frozenset(to_ref[p] for p in pair) for pair in neighbours(sol)}
    right = len(truth & neighbours(ref))
    total = len(neighbours(ref))
    print(f"owl-300 against feather-300's die: {right} of {len(truth)} placed neighbours agree "
          f"(the reference has {total}); pairing: {clarity['nearest']:.0%} of pieces with their nearest, "
          f"second nearest {clarity['second_over_nearest']}x as far")
    print(json.dumps({"benchmark": "shared_die", "neighbours_agree": right, "neighbours_placed": len(truth),
                      "reference_neighbours": total, **clarity}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
