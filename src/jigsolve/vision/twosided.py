"""Both sides of the same pieces in one input: front/back twins found by their mirrored outlines.

A person who scans the fronts of a box of pieces, turns every piece over
where it lies and scans again gives two scans of each piece: the back's
outline is the front's mirrored, and the second scan's layout is the first's
mirrored.  Solving all of them as pieces would give every piece a twin.  Twins
are found scan by scan: two scans are twins when, after a mirrored similarity
that maps one layout onto the other, most pieces land on a piece of the same
mirrored shape.  The front of a pair is the scan whose pieces show more
colour (a picture); the backs are left out of the solve and named.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..config import check_numbers
from ..model import Piece
from .contour import signed_area


@dataclass(frozen=True)
class TwinConfig:
    """When two scans show the two sides of the same pieces.

    Attributes
    ----------
    mode : str
        "auto": look for twins; "off": never.
    shape_ratio : float
        A twin's mirrored shape differs by less than this fraction of the median difference between
        the two scans' pieces.
    layout_tolerance : float
        A twin lies within this fraction of a piece's size of where the layouts' similarity puts it.
    min_fraction : float
        Two scans are twins when at least this fraction of their pieces are twins.
    count_tolerance : float
        Only scans whose piece counts differ by at most this fraction are compared.
    seeds : int
        The layouts' similarity is tried through every two of this many surest shape twins.
    gate : float
        Scans whose best one-to-one shape twins differ by more than this fraction of the median
        difference (measured: 0.05 to 0.064 for twin scans, from 0.08 for others) are no twins.
    front_contrast : float
        Two scans are twins only when one's colours spread at least this many times the other's: the front
        shows the picture, the back is plain (measured: 1.47 to 2.5 times on atsmon-varon-572's 19 pairs of
        scans, at most 1.04 between plain synthetic scans).  Shapes alone do not tell: the generator's
        different pieces, mirrored, are as alike as a photo's twins.
    """

    mode: str = "auto"
    shape_ratio: float = 0.5
    layout_tolerance: float = 0.35
    min_fraction: float = 0.7
    count_tolerance: float = 0.1
    seeds: int = 12
    gate: float = 0.12
    front_contrast: float = 1.25

    def __post_init__(self) -> None:
        if self.mode not in ("auto", "off"):
            raise ValueError(f"TwinConfig.mode must be 'auto' or 'off', got {self.mode!r}")
        check_numbers(self, positive=("shape_ratio", "layout_tolerance", "min_fraction", "front_contrast"))


def side_profiles(piece: Piece) -> np.ndarray:
    """Each side's deviation from its chord, outward positive, over the chord's length: (4, m).

    Parameters
    ----------
    piece : Piece
        With side sample points (relative to its centroid).

    Returns
    -------
    ndarray (4, m)
    """
    out = []
    for side in piece.sides:
        pts = np.asarray(side.points, float)
        a, b = pts[0], pts[-1]
        L = max(float(np.linalg.norm(b - a)), 1e-9)
        n = np.array([a[1] - b[1], b[0] - a[0]]) / L
        if n @ (a + b) < 0:   # outward: away from the centroid, the points' origin
            n = -n
        out.append((pts - a) @ n / L)
    return np.array(out)


def mirrored_shape_costs(front: np.ndarray, back: np.ndarray) -> np.ndarray:
    """Mean squared difference of every piece's profiles against every other's mirrored, best of 4 turns.

    Mirroring runs the sides in the opposite order and each side backwards.

    Parameters
    ----------
    front, back : ndarray (a, 4, m), (b, 4, m)
        :func:`side_profiles` of two sets of pieces.

    Returns
    -------
    ndarray (a, b)
    """
    A = front.reshape(len(front), -1)
    rev = back[:, :, ::-1]
    best = np.full((len(front), len(back)), np.inf)
    for c in range(4):
        Q = rev[:, [(c - k) % 4 for k in range(4)]].reshape(len(back), -1)
        d = (A * A).sum(1)[:, None] + (Q * Q).sum(1)[None, :] - 2 * A @ Q.T
        best = np.minimum(best, d / A.shape[1])
    return best


def twin_pairs(a: list[Piece], b: list[Piece], cfg: TwinConfig = TwinConfig(),
               profiles: tuple[np.ndarray, np.ndarray] | None = None) -> list[tuple[int, int]]:
    """The pieces of scan ``b`` that are the other side of pieces of scan ``a``, as index pairs.

    Parameters
    ----------
    a, b : list of Piece
        The pieces of two scans.
    cfg : TwinConfig
    profiles : (ndarray, ndarray), optional
        Their :func:`side_profiles`, when already computed.

    Returns
    -------
    list of (int, int)
        (index in ``a``, index in ``b``); empty unless at least ``cfg.min_fraction`` of the pieces
        pair up both by mirrored shape and by the scans' mirrored layout.
    """
    if min(len(a), len(b)) < 3 or abs(len(a) - len(b)) > cfg.count_tolerance * max(len(a), len(b)):
        return []
    cost, r, c = _one_to_one(*(profiles or (_profiles(a), _profiles(b))))
    alike = cost < cfg.shape_ratio * float(np.median(cost))
    if alike.any(axis=1).sum() < cfg.min_fraction * min(len(a), len(b)) or \
            np.median(cost[r, c]) > cfg.gate * np.median(cost):
        return []
    size = float(np.median([np.sqrt(abs(signed_area(np.asarray(p.corners, float)))) for p in a + b]))
    seeds = sorted(((cost[i, j], i, j) for i, j in zip(r, c) if alike[i, j]))[:cfg.seeds]
    near = _best_layout(np.array([p.centroid for p in a]), np.array([p.centroid for p in b]), seeds, alike,
                        cfg.layout_tolerance * size)
    if near is None:
        return []
    rr, cc = linear_sum_assignment(np.where(near & alike, cost, 1e9))
    if sum(near[i, j] and alike[i, j] for i, j in zip(rr, cc)) < cfg.min_fraction * min(len(a), len(b)):
        return []
    # The layout decides the rest: each piece's twin is the one where the similarity puts it.
    rr, cc = linear_sum_assignment(np.where(near, cost, 1e9))
    return [(int(i), int(j)) for i, j in zip(rr, cc) if near[i, j]]


def _best_layout(ca: np.ndarray, cb: np.ndarray, seeds: list, alike: np.ndarray, tolerance: float):
    """Of the similarities through every two seed twins (the layout kept or mirrored), the one that brings
    the most pieces of ``ca`` near a piece of ``cb`` of the same shape: its (a, b) "near" matrix, or None."""
    if len(seeds) < 2:
        return None
    i, j = np.array([(s[1], s[2]) for s in seeds]).T
    k1, k2 = np.array(list(combinations(range(len(seeds)), 2))).T
    w = cb[:, 0] + 1j * cb[:, 1]
    best, best_count = None, -1
    # Pieces turned over where they lie keep the layout; a sheet turned over mirrors it.
    for flip in (1.0, -1.0):
        z = flip * ca[:, 0] + 1j * ca[:, 1]
        dz = z[i[k2]] - z[i[k1]]
        ok = np.abs(dz) > 1e-9
        m = np.where(ok, (w[j[k2]] - w[j[k1]]) / np.where(ok, dz, 1), 0)   # scale and turn, as one complex
        ok &= (np.abs(m) > 0.5) & (np.abs(m) < 2.0)          # scans of one box at other resolutions
        t = w[j[k1]] - m * z[i[k1]]
        moved = m[:, None] * z[None, :] + t[:, None]             # (hypotheses, a)
        near = np.abs(moved[:, :, None] - w[None, None, :]) < tolerance * np.maximum(np.abs(m), 1.0)[:, None, None]
        count = (near & alike[None]).any(axis=2).sum(axis=1)
        count[~ok] = -1
        h = int(np.argmax(count))
        if count[h] > best_count:
            best, best_count = near[h], int(count[h])
    return best


def colourfulness(pieces: list[Piece]) -> float:
    """The median spread of the colours along the pieces' sides (Lab units): a picture's is large.

    Parameters
    ----------
    pieces : list of Piece

    Returns
    -------
    float
        0 when the pieces carry no colours.
    """
    spreads = [float(np.asarray(s.colours, float).reshape(-1, 3).std(axis=0).mean())
               for p in pieces for s in p.sides if s.colours is not None]
    return float(np.median(spreads)) if spreads else 0.0


def _profiles(pieces: list[Piece]) -> np.ndarray:
    return np.array([side_profiles(p) for p in pieces])


def _one_to_one(pa: np.ndarray, pb: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The mirrored shape costs of two sets of profiles and their cheapest one-to-one pairing (rows, cols)."""
    cost = mirrored_shape_costs(pa, pb)
    r, c = linear_sum_assignment(cost)
    return cost, r, c


def _shape_twins(a: list[Piece], b: list[Piece]) -> tuple[float, list[tuple[int, int]]]:
    """The one-to-one pairing of two scans' pieces by mirrored shape alone, and its median over the median."""
    cost, r, c = _one_to_one(_profiles(a), _profiles(b))
    return float(np.median(cost[r, c]) / max(float(np.median(cost)), 1e-12)), list(zip(r.tolist(), c.tolist()))


def scan_twins(by_scan: dict[str, list[Piece]], cfg: TwinConfig = TwinConfig()) -> dict[tuple[str, str], list]:
    """The scans that show the other side of another scan's pieces, with the pairs of pieces.

    Scans pair first by mirrored shape and layout (:func:`twin_pairs`); when most scans pair so,
    the input holds both sides, and the scans left over pair by mirrored shape alone, each with
    the one it fits best both ways (pieces moved when they were turned over).

    Parameters
    ----------
    by_scan : dict of str to list of Piece
        Each scan's pieces.
    cfg : TwinConfig

    Returns
    -------
    dict of (str, str) to list of (int, int)
        (scan, twin scan) -> (index in the first, index in the second) per piece pair.
    """
    names = sorted(by_scan)
    prof = {n: _profiles(by_scan[n]) for n in names if by_scan[n]}
    colour = {n: colourfulness(by_scan[n]) for n in prof}

    def front_and_back(x: str, y: str) -> bool:
        lo, hi = sorted((colour[x], colour[y]))
        return hi >= cfg.front_contrast * lo and hi > 0

    twins: dict = {}
    for x, y in combinations(names, 2):
        if x in _paired(twins) or y in _paired(twins) or x not in prof or y not in prof or not front_and_back(x, y):
            continue
        pairs = twin_pairs(by_scan[x], by_scan[y], cfg, (prof[x], prof[y]))
        if pairs:
            twins[(x, y)] = pairs
    left = [n for n in names if n not in _paired(twins) and len(by_scan[n]) >= 3]
    if 2 * len(twins) < 0.5 * len(names) or len(left) < 2:
        return twins
    fit = {(x, y): _shape_twins(by_scan[x], by_scan[y]) for x, y in combinations(left, 2)
           if abs(len(by_scan[x]) - len(by_scan[y])) <= cfg.count_tolerance * max(len(by_scan[x]), len(by_scan[y]))
           and front_and_back(x, y)}
    for (x, y), (ratio, pairs) in sorted(fit.items(), key=lambda kv: kv[1][0]):
        if ratio <= cfg.gate and x not in _paired(twins) and y not in _paired(twins):
            twins[(x, y)] = pairs
    return twins


def _leftover_twins(a: list[Piece], b: list[Piece], pairs: list) -> list[tuple[int, int]]:
    """In two twin scans, the pieces the layout left unpaired, paired by mirrored shape."""
    done_a, done_b = {i for i, _ in pairs}, {j for _, j in pairs}
    ia = [i for i in range(len(a)) if i not in done_a]
    ib = [j for j in range(len(b)) if j not in done_b]
    if not ia or not ib:
        return []
    _, rest = _shape_twins([a[i] for i in ia], [b[j] for j in ib])
    return [(ia[i], ib[j]) for i, j in rest]


def _paired(twins: dict) -> set:
    return {n for pair in twins for n in pair}


def set_aside_backs(pieces: list[Piece], cfg: TwinConfig = TwinConfig()) -> tuple[list[Piece], list[dict], list]:
    """Keep one side of each piece scanned on both sides: the front (the scan with more colour).

    Parameters
    ----------
    pieces : list of Piece
    cfg : TwinConfig

    Returns
    -------
    (kept, backs, scans) : (list of Piece, list of dict, list of (str, str, int))
        The pieces to solve; a rejected entry per back left out, naming its front; and per pair of
        twin scans (front scan, back scan, pieces paired).
    """
    if cfg.mode == "off":
        return pieces, [], []
    by_scan: dict[str, list[Piece]] = {}
    for p in pieces:
        by_scan.setdefault(p.source, []).append(p)
    twins = scan_twins(by_scan, cfg)
    dropped: dict[int, Piece] = {}
    scans = []
    for (x, y), pairs in twins.items():
        pairs = pairs + _leftover_twins(by_scan[x], by_scan[y], pairs)
        front, back, swap = (x, y, False) if colourfulness(by_scan[x]) >= colourfulness(by_scan[y]) else (y, x, True)
        for i, j in pairs:
            f, b = (by_scan[y][j], by_scan[x][i]) if swap else (by_scan[x][i], by_scan[y][j])
            dropped[b.id] = f
        scans.append((front, back, len(pairs)))
    backs = [{"source": p.source, "centroid": [round(float(v), 2) for v in p.centroid],
              "reason": f"the back of piece {dropped[p.id].id} (its front, in {dropped[p.id].source}, is solved)"}
             for p in pieces if p.id in dropped]
    return [p for p in pieces if p.id not in dropped], backs, scans
