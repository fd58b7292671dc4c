"""atsmon-varon-572 judged cell by cell against the solved picture that came with it.

    .venv/bin/python benchmarks/solved_picture.py [--solution DIR]

The folder's `solver_output_solved.jpg` (the source solver's answer, taken as the truth) shows the picture
assembled with every piece's outline drawn in black.  The outlines cut the picture into regions, one per
piece; their centroids fall into rows and columns.  Each piece of a solution (the fronts: the backs are set
aside) is brought to the picture's scale and turned so that its sides lie along the axes, then compared, in
each of its four turns, with every region: by shape (one minus the overlap of the two masks, over their
union) and by colour (the mean CIELAB difference where both are inside).  One assignment over all pieces
pairs each with a region, and so with a cell.  The script prints how clear that pairing is (the pieces whose
own nearest region is their pair; the median ratio of nearest to second-nearest), then scores the solution's
placed neighbours against those cells (:func:`jigsolve.score.score_by_cells`: the grid in one turn), beside
what a random placement would agree on, and counts the placed neighbours that are true ones in any turn (a
cluster put together right but turned against the rest).  The solution is by default that of
`benchmarks/solve.py --part real`.  Ends with one JSON line.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import cv2
import numpy as np
from scipy.optimize import linear_sum_assignment

from jigsolve.model import read_solution
from jigsolve.score import adjacent_pairs, turned_step, grid_symmetries, score_by_cells

ROOT = Path(__file__).resolve().parents[1]
FOLDER = ROOT.parent / "shared" / "data" / "atsmon-varon-572"
SOLVED = FOLDER / "solver_output_solved.jpg"
DEFAULT = ROOT / "bench-out" / "solve" / "real_atsmon-varon-572"
HALF = 80     # px of the solved picture round each centroid (a cell is about 80 px)
SHAPE_PX = 2  # the masks compared at every 2nd px
COLOUR_GRID = 20  # the colours compared on a 20 x 20 grid


def picture_regions(bgr: np.ndarray, dark: int = 80, line: int = 2) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The regions the drawn outlines cut the solved picture into: labels, the piece-sized ones' label
    numbers and their centroids (x, y).  Outline: every channel under ``dark``, widened by ``line`` px."""
    lines = cv2.dilate((bgr.max(axis=2) < dark).astype(np.uint8), np.ones((2 * line + 1,) * 2, np.uint8))
    _, labels, stats, centroids = cv2.connectedComponentsWithStats(1 - lines, connectivity=4)
    area = stats[:, cv2.CC_STAT_AREA]
    typical = np.median(area[1:][area[1:] > 1000])
    keep = np.flatnonzero((area > 0.5 * typical) & (area < 1.6 * typical))
    keep = keep[keep > 0]
    return labels, keep, centroids[keep]


def grid_index(values: np.ndarray, gap: float = 20.0) -> np.ndarray:
    """Row (or column) of each centroid coordinate: a new one wherever the sorted values jump by over ``gap``."""
    order = np.argsort(values)
    index = np.zeros(len(values), int)
    index[order] = np.r_[0, np.cumsum(np.diff(values[order]) > gap)]
    return index


def _window(image: np.ndarray, affine: np.ndarray, size: int) -> np.ndarray:
    """``image`` mapped by ``affine`` into the 2 HALF px window round a centroid, brought to size x size."""
    window = cv2.warpAffine(image, affine, (2 * HALF, 2 * HALF), flags=cv2.INTER_LINEAR)
    return cv2.resize(window, (size, size), interpolation=cv2.INTER_AREA)


def region_views(labels: np.ndarray, keep: np.ndarray, centroids: np.ndarray, lab: np.ndarray) -> tuple:
    """Each region's mask (grown back over the outline's width), its inside (shrunk) and its colours, in a
    window round its centroid: (n, d) float32, (n, g, g) bool, (n, g, g, 3) float32."""
    k = np.ones((5, 5), np.uint8)
    shapes, insides, colours = [], [], []
    for r, (x, y) in zip(keep, centroids):
        at = np.float32([[1, 0, HALF - x], [0, 1, HALF - y]])
        mask = (labels == r).astype(np.uint8)
        shapes.append(_window(cv2.dilate(mask, k).astype(np.float32), at, 2 * HALF // SHAPE_PX).ravel())
        insides.append(_window(cv2.erode(mask, k).astype(np.float32), at, COLOUR_GRID) > 0.99)
        colours.append(_window(lab, at, COLOUR_GRID))
    return np.array(shapes, np.float32), np.array(insides), np.array(colours, np.float32)


def _square_on(piece, scale: float) -> np.ndarray:
    """The affine map taking a piece's scan to the window: turned so its sides lie along the axes (the mean
    of its four sides' angles, modulo 90 degrees), scaled, its centroid at the centre."""
    corners = np.asarray(piece.corners, float)
    sides = np.roll(corners, -1, axis=0) - corners
    turn = np.angle(np.mean(np.exp(4j * np.arctan2(sides[:, 1], sides[:, 0])))) / 4
    c, s = np.cos(-turn) * scale, np.sin(-turn) * scale
    cx, cy = np.asarray(piece.centroid, float)
    return np.float32([[c, -s, HALF - (c * cx - s * cy)], [s, c, HALF - (s * cx + c * cy)]])


def piece_views(pieces: list, scale: float) -> tuple:
    """Each piece's mask, inside and colours as :func:`region_views`, in each of its four turns:
    (n, 4, d), (n, 4, g, g), (n, 4, g, g, 3)."""
    scans: dict = {}
    k = np.ones((5, 5), np.uint8)
    shapes, insides, colours = [], [], []
    for p in pieces:
        if p.source not in scans:
            scans[p.source] = cv2.cvtColor(cv2.imread(p.source), cv2.COLOR_BGR2LAB).astype(np.float32)
        at = _square_on(p, scale)
        mask = np.zeros(scans[p.source].shape[:2], np.uint8)
        cv2.fillPoly(mask, [np.round(np.asarray(p.outline) * 4).astype(np.int32)], 1, shift=2)
        shape = _window(mask.astype(np.float32), at, 2 * HALF // SHAPE_PX)
        inside = _window(cv2.erode(mask, k).astype(np.float32), at, COLOUR_GRID) > 0.99
        colour = _window(scans[p.source], at, COLOUR_GRID)
        shapes.append([np.rot90(shape, q).ravel() for q in range(4)])
        insides.append([np.rot90(inside, q) for q in range(4)])
        colours.append([np.rot90(colour, q) for q in range(4)])
    return np.array(shapes, np.float32), np.array(insides), np.array(colours, np.float32)


def pair_costs(pv: tuple, rv: tuple) -> np.ndarray:
    """(pieces, regions): the least over a piece's four turns of 100 x (1 - mask overlap / union) plus the mean
    CIELAB difference of the colours where both are inside."""
    (ps, pi, pc), (rs, ri, rc) = pv, rv
    inter = np.einsum("nqd,rd->nqr", ps, rs)
    cost = 100 * (1 - inter / (ps.sum(2)[:, :, None] + rs.sum(1)[None, None] - inter))
    for q in range(4):
        for j in range(len(rs)):
            both = (pi[:, q] & ri[j][None]).reshape(len(ps), -1)
            diff = np.abs(pc[:, q] - rc[j][None]).sum(-1).reshape(len(ps), -1)
            cost[:, q, j] += (diff * both).sum(1) / np.maximum(both.sum(1), 1)
    return cost.min(axis=1)


def by_turn(sol, cells: dict) -> list[int]:
    """For each turn of the grid, the solution's placed neighbours that the truth has side by side in that
    relation: their sum counts the true neighbours placed together, clusters turned against the rest too."""
    counts = [0] * 4
    for pz in sol.puzzles:
        for a, b, step in adjacent_pairs({(pl.row, pl.col): pl.piece for pl in pz.placements}):
            x, y = cells.get(a), cells.get(b)
            if x and y:
                counts = [n + (turned_step((y[1] - x[1], y[2] - x[2]), sym) == step)
                          for n, sym in zip(counts, grid_symmetries(False))]
    return counts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--solution", type=Path, default=DEFAULT, help="a folder with solution.json (default: %(default)s)")
    args = ap.parse_args()
    if not SOLVED.is_file():
        sys.exit(f"benchmarks: the solved picture {SOLVED} is missing")
    if not (args.solution / "solution.json").is_file():
        sys.exit(f"benchmarks: no solution.json in {args.solution}: run benchmarks/solve.py --part real first, or "
                 "give --solution")
    sol = read_solution(args.solution / "solution.json")
    pieces = list(sol.pieces)
    bgr = cv2.imread(str(SOLVED))
    labels, keep, centroids = picture_regions(bgr)
    rows, cols = grid_index(centroids[:, 1]), grid_index(centroids[:, 0])
    areas = [cv2.contourArea(np.asarray(p.outline, np.float32)) for p in pieces]
    scale = float(np.sqrt(np.median(np.bincount(labels.ravel())[keep]) / np.median(areas)))
    cost = pair_costs(piece_views(pieces, scale),
                      region_views(labels, keep, centroids, cv2.cvtColor(bgr, cv2.COLOR_BGR2LAB).astype(np.float32)))
    pi, ri = linear_sum_assignment(cost)
    nearest = np.sort(cost, axis=1)
    cells = {pieces[i].id: (0, int(rows[j]), int(cols[j])) for i, j in zip(pi, ri)}
    fs = score_by_cells(sol, cells)
    chance = fs.made * fs.true_adjacencies / (len(cells) * (len(cells) - 1) / 2)
    out = {"benchmark": "solved_picture", "regions": len(keep), "grid": [int(rows.max()) + 1, int(cols.max()) + 1],
           "pieces": len(pieces), "paired": len(cells),
           "own_nearest": round(float(np.mean(cost.argmin(axis=1)[pi] == ri)), 3),
           "nearest_over_second": round(float(np.median(nearest[:, 0] / nearest[:, 1])), 3),
           "true_neighbours": fs.true_adjacencies, "found": fs.found, "placed_neighbours": fs.made,
           "wrong": fs.wrong, "found_by_chance": round(chance, 1), "side_by_side_by_turn": by_turn(sol, cells)}
    print(f"{len(keep)} regions ({out['grid'][0]} x {out['grid'][1]}) paired with {len(cells)} of {len(pieces)} "
          f"pieces; {out['own_nearest']:.1%} are their own nearest region (median nearest / second "
          f"{out['nearest_over_second']}). The solution finds {fs.found} of {fs.true_adjacencies} true neighbours; "
          f"{fs.wrong} of its {fs.made} placed neighbours are wrong (a random placement would find about "
          f"{chance:.0f}); in any turn of the grid {sum(out['side_by_side_by_turn'])} placed neighbours are true ones "
          f"(by turn: {out['side_by_side_by_turn']})", file=sys.stderr)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
