"""Assembly without a frame: clusters grown from the surest matings.

The paper's global assembly (Burdea & Wolfson, II-C) starts from the frame; a fragment, part of a box or a
broken object has none.  Here every piece starts as a cluster of its own, placed in a grid of its own.
Matings are taken surest first: a mutual best pair, by its margin over the second best of either side
and costing little, joins two clusters when their placements then agree -- no two pieces in one cell, every
adjacency the join makes a plausible mating, flat (frame) sides only on one border line per direction with
nothing beyond it.
Then every other mating joins clusters only where it closes a loop: two or more adjacencies made at once,
every one plausible (a 2 x 2 block closes), but for one in four along a long seam.  The clusters are grown
small into large, so a piece is moved O(log n) times.  Without a frame, a piece that then hangs by one mating
moves into a hole of its cluster where it closes loops, and the loops are closed again (:func:`reseat_leaves`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..config import check_numbers
from ..match import Candidates
from .interior import adjacent_matings, neighbour_cost
from .sides import BIG, BOTTOM, LEFT, OPPOSITE, RIGHT, STEP, TOP, PairCost, facing

__all__ = ["ClusterConfig", "Cluster", "grow_clusters", "cluster_cells"]


@dataclass(frozen=True)
class ClusterConfig:
    """Frame-free assembly: when two clusters may be joined.

    Attributes
    ----------
    max_ratio : float
        A mating joins two clusters on its own when its cost is below ``max_ratio`` times the cheapest other
        candidate of either of its sides (1: a mutual best pair; lower asks for a margin)
    sure : float
        and at most ``sure`` median best scores (a true mating costs up to about 1.1 on synthetic and real
        sets; a piece whose true mate is missing often finds a mutual best one dearer than that),
    clear : float
        or, at any plausible cost, when its cost is below ``clear`` times that other candidate's (a few pieces
        give a poor median: a 1 x 4 strip's true mating costs 1.74 medians with a margin of 0.07; on random
        halves of 8 x 13s no false mutual best pair under 0.5 costs over 1.5 medians).
    plausible : float
        Every adjacency a join makes costs at most this many median best scores (a typical true mating's
        cost, ``PairCost.median_best``), but for one in four of a join that makes four or more.
    loop_min : int
        A mating that is no mutual best (or lacks the margin) joins two clusters only when the join makes at
        least this many adjacencies at once: a loop closes.
    """

    max_ratio: float = 1.0
    sure: float = 1.5
    clear: float = 0.5
    plausible: float = 3.0
    loop_min: int = 2

    def __post_init__(self) -> None:
        check_numbers(self, positive=("max_ratio", "sure", "clear", "plausible"), at_least_one=("loop_min",))


def _ext(direction: int, r: int, c: int) -> int:
    """How far cell (r, c) lies towards ``direction``: -col for left, row for bottom, col, -row for top."""
    return (-c, r, c, -r)[direction]


def rotate_cell(r: int, c: int, k: int) -> tuple[int, int]:
    """Cell (r, c) turned ``k`` quarter turns, as the pieces' orientations advance by ``k``."""
    for _ in range(k % 4):
        r, c = c, -r
    return r, c


@dataclass(eq=False)
class Cluster:
    """Pieces placed in one grid of their own.

    Attributes
    ----------
    where : dict
        piece -> (row, col, orientation); orientation o: side (o + d) % 4 faces direction d.
    cells : dict
        (row, col) -> piece.
    border : list of 4 tuples
        Per direction d: (the line of the flat sides facing d or None, the furthest extent towards d of
        every piece, the furthest of the pieces whose side facing d is not flat).
    """

    where: dict = field(default_factory=dict)
    cells: dict = field(default_factory=dict)
    border: list = field(default_factory=list)


def _border(placed: list[tuple[int, int, int, int]], flats: dict) -> list | None:
    """The border summary of pieces (piece, row, col, orientation); None when two lines face one way."""
    out = []
    for d in range(4):
        line, far, open_far = None, -10**9, -10**9
        for pid, r, c, o in placed:
            e = _ext(d, r, c)
            far = max(far, e)
            if facing(o, d) in flats[pid]:
                if line is not None and line != e:
                    return None
                line = e
            else:
                open_far = max(open_far, e)
        out.append((line, far, open_far))
    return out


def _join_borders(a: list, b: list) -> list | None:
    """Two clusters' border summaries together; None when flat sides would face a piece or disagree."""
    out = []
    for (la, fa, oa), (lb, fb, ob) in zip(a, b):
        if la is not None and lb is not None and la != lb:
            return None
        line, far, open_far = (la if la is not None else lb), max(fa, fb), max(oa, ob)
        if line is not None and (far > line or open_far >= line):
            return None
        out.append((line, far, open_far))
    return out


def _try_join(A: Cluster, B: Cluster, a: tuple[int, int], b: tuple[int, int], cost: PairCost, bound: float,
              flats: dict):
    """Place B beside A so that side ``a`` (in A) mates side ``b`` (in B).

    Returns (B's pieces in A's grid, adjacencies made, how many of them cost over ``bound``, joined border)
    or None when the placements disagree: a cell taken twice, a mating that cannot be, a flat side facing a
    piece.
    """
    (p, s), (q, t) = a, b
    rp, cp, op = A.where[p]
    d = (s - op) % 4
    dr, dc = STEP[d]
    oq = (t - OPPOSITE[d]) % 4
    k = (oq - B.where[q][2]) % 4
    qr, qc = rotate_cell(B.where[q][0], B.where[q][1], k)
    sr, sc = rp + dr - qr, cp + dc - qc
    placed = []
    for pid, (r, c, o) in B.where.items():
        r2, c2 = rotate_cell(r, c, k)
        cell = (r2 + sr, c2 + sc)
        if cell in A.cells:
            return None
        placed.append((pid, cell[0], cell[1], (o + k) % 4))
    made = dear = 0
    for pid, r, c, o in placed:
        for d2, (er, ec) in STEP.items():
            n = A.cells.get((r + er, c + ec))
            if n is None:
                continue
            mating = cost((pid, facing(o, d2)), (n, facing(A.where[n][2], OPPOSITE[d2])))
            if mating >= BIG:
                return None
            made += 1
            dear += mating > bound
    mine = _border(placed, flats)
    border = None if mine is None else _join_borders(A.border, mine)
    return None if border is None else (placed, made, dear, border)


def _edges(cost: PairCost, cand: Candidates, bound: float) -> list[tuple[float, float, tuple, tuple]]:
    """Every candidate mating under ``bound``: (cost over the cheapest other candidate of either side,
    cost, side a, side b), surest first."""
    t = cand.table
    pairs: dict[tuple, None] = {}
    for i, j in zip(cand.tab.tolist(), cand.blank.tolist()):
        a, b = (int(t.piece[i]), int(t.side[i])), (int(t.piece[j]), int(t.side[j]))
        if a[0] != b[0]:
            pairs[(a, b) if a <= b else (b, a)] = None
    costs = {key: cost(*key) for key in pairs}
    by_side: dict = {}
    for (a, b), c in costs.items():
        by_side.setdefault(a, []).append(c)
        by_side.setdefault(b, []).append(c)
    for v in by_side.values():
        v.sort()
    out = []
    for (a, b), c in costs.items():
        if c > bound:
            continue
        others = [(v[1] if len(v) > 1 else bound) if v[0] == c else v[0] for v in (by_side[a], by_side[b])]
        out.append((c / max(min(others), 1e-12), c, a, b))
    # Two pieces that are each other's best on two pairs of sides: which of the two is right is no surer
    # than the other (blue-9-blackbg), so neither joins on its own.
    mutual: dict = {}
    for r, _, a, b in out:
        if r < 1.0:
            mutual[(a[0], b[0])] = mutual.get((a[0], b[0]), 0) + 1
    out = [(max(r, 1.0) if mutual.get((a[0], b[0]), 0) > 1 else r, c, a, b) for r, c, a, b in out]
    out.sort(key=lambda e: (e[0], e[1], e[2], e[3]))
    return out


def grow_clusters(pieces: list[int], cost: PairCost, cand: Candidates, cfg: ClusterConfig = ClusterConfig(),
                  strip: bool = False, reseat: bool = False) -> list[Cluster]:
    """Clusters of placed pieces grown from the surest matings, without a frame.

    Parameters
    ----------
    pieces : list of int
        The piece ids.
    cost : PairCost
        Mating costs (with the verification loop's feedback, when there is one).
    cand : Candidates
        The candidate matings of every side (II-B 7).
    cfg : ClusterConfig
    strip : bool
        The pieces make a strip (one row): no loop can confirm a mating, so after the loops every mutual
        best pair that is plausible joins too.
    reseat : bool
        Then move each piece that hangs by one mating into a hole of its cluster where it closes loops
        (:func:`reseat_leaves`), and close loops again: on a block cut from a larger puzzle a piece whose true
        mate is missing finds a wrong one as sure as a true mating (sartore-64-masks).

    Returns
    -------
    list of Cluster
        Largest first; a piece no mating joined is a cluster of one.
    """
    flats = {p: cost.flats(p) for p in pieces}
    owner = {}
    for p in pieces:
        owner[p] = Cluster({p: (0, 0, 0)}, {(0, 0): p}, _border([(p, 0, 0, 0)], flats))  # one piece: never None
    bound = cfg.plausible * cost.median_best
    edges = [e for e in _edges(cost, cand, bound) if e[2][0] in owner and e[3][0] in owner]
    sure = cfg.sure * cost.median_best
    # The sure mutual best pairs join on their own; every other mating (the dearer mutual best pairs too:
    # pieces whose true mate is missing find a wrong one that is often mutual best) only where it closes a loop.
    tree = [e for e in edges if e[0] < cfg.max_ratio and (e[1] <= sure or e[0] < cfg.clear)]
    for _, _, a, b in tree:
        _join(owner, a, b, cost, bound, flats, 1)
    rest = sorted(set(edges) - set(tree), key=lambda e: (e[1], e[2], e[3]))
    _close_loops(owner, rest, cost, bound, flats, cfg.loop_min)
    if reseat and reseat_leaves(owner, edges, cost, bound, flats, sure):
        _close_loops(owner, rest, cost, bound, flats, cfg.loop_min)
    for _, _, a, b in (e for e in edges if strip and e[0] < cfg.max_ratio):
        _join(owner, a, b, cost, bound, flats, 1)
    found = {id(c): c for c in owner.values()}
    return sorted(found.values(), key=lambda c: (-len(c.where), min(c.where)))


def _close_loops(owner: dict, edges: list, cost: PairCost, bound: float, flats: dict, need: int) -> None:
    """Join clusters by matings that close a loop (``need`` adjacencies at once), cheapest first, until none."""
    while any([_join(owner, a, b, cost, bound, flats, need) for _, _, a, b in edges]):
        pass


def _join(owner: dict, a: tuple, b: tuple, cost: PairCost, bound: float, flats: dict, need: int) -> bool:
    """Join the clusters of sides a and b, the smaller into the larger, when :func:`_try_join` agrees and
    the join makes at least ``need`` adjacencies."""
    A, B = owner[a[0]], owner[b[0]]
    if A is B:
        return False
    if len(B.where) > len(A.where):
        A, B, a, b = B, A, b, a
    got = _try_join(A, B, a, b, cost, bound, flats)
    # A long seam may hold one poor mating (horses-numbered-104: one of 15 at 3.8 medians): one in four made
    # may cost over the bound, none of a join that makes fewer than four.
    if got is None or got[1] - got[2] < need or 4 * got[2] > got[1]:
        return False
    placed, _, _, border = got
    for pid, r, c, o in placed:
        A.where[pid] = (r, c, o)
        A.cells[(r, c)] = pid
        owner[pid] = A
    A.border = border
    return True


def _leaves(cluster: Cluster) -> list[int]:
    """The pieces of a cluster of three or more that have exactly one placed neighbour."""
    if len(cluster.where) < 3:
        return []
    return sorted(p for p, (r, c, _) in cluster.where.items()
                  if sum((r + dr, c + dc) in cluster.cells for dr, dc in STEP.values()) == 1)


def _without(cluster: Cluster, pid: int, flats: dict) -> Cluster:
    """The cluster less one piece (its border summary made again)."""
    return _cluster_of({p: w for p, w in cluster.where.items() if p != pid}, flats)


def _cluster_of(where: dict, flats: dict) -> Cluster:
    """The cluster of the pieces ``where`` places (piece -> (row, col, orientation)): its cells and its border
    summary (None when two lines face one way) made from them."""
    border = _border([(p, r, c, o) for p, (r, c, o) in where.items()], flats)
    return Cluster(where, {(r, c): p for p, (r, c, _) in where.items()}, border)


def _placed(cluster: Cluster, cell: tuple[int, int]) -> tuple[int, int] | None:
    """(piece, orientation) in a cluster's cell, or None: the grid lookup :func:`.interior.neighbour_cost` reads."""
    pid = cluster.cells.get(cell)
    return None if pid is None else (pid, cluster.where[pid][2])


def _hole_for(rest: Cluster, pid: int, edges: list, cost: PairCost, bound: float, flats: dict, mean_bound: float):
    """The best place in ``rest`` for piece ``pid`` that closes loops: (placed, border) where it makes three
    adjacencies or more, each under ``bound``, their mean under ``mean_bound``; None when there is none.
    ``edges``: the candidate matings of ``pid``'s sides."""
    alone = Cluster({pid: (0, 0, 0)}, {(0, 0): pid}, _border([(pid, 0, 0, 0)], flats))
    best = None
    for _, _, a, b in edges:
        if (b if a[0] == pid else a)[0] not in rest.where:
            continue
        mine, theirs = (a, b) if a[0] == pid else (b, a)
        got = _try_join(rest, alone, theirs, mine, cost, bound, flats)
        if got is None or got[1] < 3 or got[2]:
            continue
        (_, r, c, o), = got[0]
        mean = neighbour_cost(lambda cell: _placed(rest, cell), cost, (r, c), pid, o) / got[1]
        if mean <= mean_bound and (best is None or (-got[1], mean) < best[0]):
            best = ((-got[1], mean), got)
    return None if best is None else (best[1][0], best[1][3])


def reseat_leaves(owner: dict, edges: list, cost: PairCost, bound: float, flats: dict, mean_bound: float) -> int:
    """Move each piece that hangs by one mating to a hole of its cluster where it makes three adjacencies or
    more, each plausible (under ``bound``) and costing ``mean_bound`` on average: loops confirm the hole,
    nothing confirms the one mating.  Returns how many pieces moved."""
    by_piece: dict[int, list] = {}
    for e in edges:
        if e[2][0] != e[3][0]:
            by_piece.setdefault(e[2][0], []).append(e)
            by_piece.setdefault(e[3][0], []).append(e)
    moved = 0
    for cluster in {id(c): c for c in owner.values()}.values():
        for pid in _leaves(cluster):
            if pid not in _leaves(cluster):
                continue   # an earlier move gave it a second neighbour
            rest = _without(cluster, pid, flats)
            hole = None if rest.border is None else _hole_for(rest, pid, by_piece.get(pid, []), cost, bound, flats,
                                                              mean_bound)
            if hole is None:
                continue
            (_, r, c, o), = hole[0]
            del cluster.cells[cluster.where[pid][:2]]
            cluster.where[pid] = (r, c, o)
            cluster.cells[(r, c)] = pid
            cluster.border = hole[1]
            moved += 1
    return moved


def cluster_cells(cluster: Cluster, turn: int = 0) -> dict[tuple[int, int], tuple[int, int]]:
    """A cluster's cells turned ``turn`` quarter turns (every orientation advanced by it), rows and columns
    counted from 0.

    Parameters
    ----------
    cluster : Cluster
    turn : int

    Returns
    -------
    dict
        (row, col) -> (piece, orientation).
    """
    turned = {pid: (*rotate_cell(r, c, turn), (o + turn) % 4) for pid, (r, c, o) in cluster.where.items()}
    r0 = min(r for r, _, _ in turned.values())
    c0 = min(c for _, c, _ in turned.values())
    return {(r - r0, c - c0): (pid, o) for pid, (r, c, o) in sorted(turned.items())}


def border_directions(r: int, c: int, rows: int, cols: int) -> set[int]:
    """The directions in which cell (r, c) of a rows x cols grid lies on the border (where its flat sides face)."""
    return ({LEFT} if c == 0 else set()) | ({RIGHT} if c == cols - 1 else set()) | \
        ({TOP} if r == 0 else set()) | ({BOTTOM} if r == rows - 1 else set())


def grid_placements(cluster: Cluster, rows: int, cols: int, flats: dict, misread: int = 1) -> list[dict]:
    """Every way a cluster fits a rows x cols grid by its own flat sides.

    A way is a turn and a shift that puts each piece where its flat sides face the grid's border at its cell
    (no flat side inside), and an open side on the border for at most ``misread`` pieces.

    Parameters
    ----------
    cluster : Cluster
    rows, cols : int
    flats : dict
        piece -> its flat sides.
    misread : int
        Pieces whose flat side vision may have missed (a corner read as an edge piece).

    Returns
    -------
    list of dict
        Per way, (row, col) -> (piece, orientation) in the grid.
    """
    ways = []
    for turn in range(4):
        cells = cluster_cells(cluster, turn)
        h, w = 1 + max(r for r, _ in cells), 1 + max(c for _, c in cells)
        faces = {cell: {d for d in range(4) if facing(o, d) in flats[pid]} for cell, (pid, o) in cells.items()}
        # a flat side pins its shift across the border it faces: only those shifts are tried
        pins_r = {-r for (r, _), f in faces.items() if TOP in f} | {rows - 1 - r for (r, _), f in faces.items()
                                                                      if BOTTOM in f}
        pins_c = {-c for (_, c), f in faces.items() if LEFT in f} | {cols - 1 - c for (_, c), f in faces.items()
                                                                       if RIGHT in f}
        for dr in pins_r if pins_r else range(rows - h + 1):
            for dc in pins_c if pins_c else range(cols - w + 1):
                if not (0 <= dr <= rows - h and 0 <= dc <= cols - w):
                    continue
                out = [border_directions(r + dr, c + dc, rows, cols) for r, c in faces]
                if all(f <= b for f, b in zip(faces.values(), out)) and \
                        sum(f != b for f, b in zip(faces.values(), out)) <= misread:
                    ways.append({(r + dr, c + dc): v for (r, c), v in cells.items()})
    return ways


def grid_symmetric(cells: dict, rows: int, cols: int) -> list[dict]:
    """``cells`` ((row, col) -> (piece, orientation)) and their images under the grid's turns onto itself:
    half round, and a quarter either way when the grid is square."""
    out = [cells, {(rows - 1 - r, cols - 1 - c): (p, (o + 2) % 4) for (r, c), (p, o) in cells.items()}]
    if rows == cols:
        out += [quarter_turned(cells, rows), quarter_turned(out[1], rows)]
    return out


def quarter_turned(cells: dict, rows: int) -> dict:
    """``cells`` ((row, col) -> (piece, orientation)) of a grid of ``rows`` rows turned a quarter clockwise: cell
    (r, c) goes to (c, rows - 1 - r) and each orientation advances by one."""
    return {(c, rows - 1 - r): (p, (o + 1) % 4) for (r, c), (p, o) in cells.items()}


def split_at_dearest(cluster: Cluster, cost: PairCost, flats: dict) -> list[Cluster]:
    """A cluster cut in two where its matings are dearest: its adjacencies taken out dearest first until its
    cells fall apart (a part joined wrongly meets the rest at dear matings).

    Parameters
    ----------
    cluster : Cluster
    cost : PairCost
    flats : dict
        piece -> its flat sides.

    Returns
    -------
    list of Cluster
        The two parts, the larger first; the cluster alone when it has one piece.
    """
    from scipy.cluster.hierarchy import DisjointSet   # here: scipy.cluster takes 0.2-0.3 s to import

    edges = sorted((cost(a, b), a[0], b[0]) for a, b, _ in adjacent_matings(cluster_cells(cluster)))
    # joined cheapest first, the last join that makes it whole is where it falls apart
    parts = DisjointSet(cluster.where)
    for _, a, b in edges:
        if not parts.connected(a, b):
            if parts.n_subsets == 2:
                break
            parts.merge(a, b)
    if parts.n_subsets != 2:
        return [cluster]
    # each part in the cluster's own order, the larger first, then the one with the earlier piece
    order = list(cluster.where)
    groups = sorted(([p for p in order if p in g] for g in parts.subsets()), key=lambda g: (-len(g), order.index(g[0])))
    return [_cluster_of({p: cluster.where[p] for p in ids}, flats) for ids in groups]
