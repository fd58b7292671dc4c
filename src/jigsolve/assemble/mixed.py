"""Several puzzles mixed in one input (Burdea & Wolfson, II-C: "two different puzzles").

The frame pieces of K puzzles form K closed frames.  The frames are found together as the cheapest cover of
the frame pieces by cycles, each holding four corners with equal opposite runs (a rectangle's frame), a
piece left out of every frame at a price (an integer programme, :func:`.frame.cover_by_cycles`).  Each
interior piece then goes to the puzzle of its best-mating neighbours, grown inwards from the frames, and
each puzzle is solved as one.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass

from ..config import check_numbers
from ..match import Candidates
from .clusters import ClusterConfig, grow_clusters
from .frame import FrameConfig, assemble_frame, corner_runs, cover_by_cycles, frame_costs, frame_grid, rectangular
from .sides import PairCost


class PuzzleCountError(ValueError):
    """The number of puzzles asked for does not fit the frames found."""


@dataclass(frozen=True)
class MixedConfig:
    """Finding the frames of several mixed puzzles.

    Attributes
    ----------
    leave : float
        Leaving a frame piece out of every frame costs this many median best scores: dearer than a true
        frame mating (about one), cheaper than the wrong matings that would close a frame round it.
    seconds : float
        Time budget of the integer programme (HiGHS), s; out of it (a frame with pieces missing leaves many
        near-frames to cut off), the frames are those of the clusters grown from the surest matings.
    limit : int
        Frame pieces up to which the frames are sought (n squared variables).
    """

    leave: float = 4.0
    seconds: float = 10.0
    limit: int = 600

    def __post_init__(self) -> None:
        check_numbers(self, at_least_one=("limit",), positive=("leave", "seconds"))


def frame_cover(frame_ids: list[int], corners: set[int], cost: PairCost, cfg: MixedConfig = MixedConfig()
                ) -> tuple[list[list[int]], list[int]] | None:
    """The frames of the puzzles mixed among ``frame_ids``: each a cycle through four corners whose
    opposite runs are equal, the cheapest such cover, with the frame pieces that close no frame.

    Parameters
    ----------
    frame_ids : list of int
        Frame (corner and edge) piece ids.
    corners : set of int
        The corner pieces among them.
    cost : PairCost
    cfg : MixedConfig

    Returns
    -------
    (frames, left out) or None
        Each frame's piece ids in cycle order (clockwise, as :func:`.frame.frame_costs` walks), and the ids
        left out of every frame; None when there are too many frame pieces or the budget ran out.
    """
    if not 4 <= len(frame_ids) <= cfg.limit:
        return None
    M = frame_costs(frame_ids, cost)

    def cut(cycle: list[int]) -> str | None:
        ids = [frame_ids[i] for i in cycle]
        if sum(p in corners for p in ids) != 4:
            return "set"
        runs, _ = corner_runs(ids, corners)
        return None if rectangular(runs) else "arcs"

    found = cover_by_cycles(M, cut, cfg.seconds, leave=cfg.leave * cost.median_best)
    if found is None:
        return None
    cycles, alone = found
    return [[frame_ids[i] for i in c] for c in cycles], [frame_ids[i] for i in alone]


def cluster_frames(pieces: list[int], frame_ids: list[int], corners: set[int], cost: PairCost, cand: Candidates,
                   clusters: ClusterConfig = ClusterConfig(), frame: FrameConfig = FrameConfig()
                   ) -> tuple[list[list[int]], list[int]]:
    """The frames that the clusters grown from the surest matings (:func:`.clusters.grow_clusters`) hold whole:
    a cluster's frame pieces with four corners whose cycle (:func:`.frame.assemble_frame`) has equal opposite
    runs.  The fallback of :func:`frame_cover`.

    Returns
    -------
    (frames, left out)
        As :func:`frame_cover`'s.
    """
    is_frame = set(frame_ids)
    frames = []
    for cl in grow_clusters(pieces, cost, cand, clusters):
        ids = sorted(p for p in cl.where if p in is_frame)
        if len(corners & set(ids)) != 4:
            continue
        try:
            fr = assemble_frame(ids, corners & set(ids), cost, frame)
        except ValueError:
            continue
        if rectangular(fr.runs):
            frames.append(list(fr.cycle))
    used = {p for f in frames for p in f}
    return frames, [p for p in frame_ids if p not in used]


def _votes(p: int, label: dict, cost: PairCost, cand: Candidates, depth: int) -> Counter:
    """Puzzle -> votes of piece ``p``'s sides: each side votes for the puzzle of its first labelled
    candidate among its ``depth`` best."""
    votes: Counter[int] = Counter()
    for s in range(4):
        i = cost.index.get((p, s))
        if i is None:
            continue
        for rank, (j, _) in enumerate(cand.for_side(i)[:depth]):
            q = int(cost.table.piece[j])
            if q in label:
                votes[label[q]] += 1 + 4 * (rank == 0)   # the best counts most
                break
    return votes


def assign_interior(interior: list[int], frames: list[list[int]], corners: set[int], cost: PairCost,
                    cand: Candidates, depth: int = 12, alone: Sequence[int] = ()) -> dict[int, int]:
    """Each interior piece's puzzle: grown inwards from the frames, a piece joining the puzzle of its sides'
    best candidates once one of them is placed in a puzzle (first only by best candidates, then by any of the
    ``depth`` best); the pieces that reach no frame go where interior cells are left (their mates may be
    misread), the puzzle with the most first.

    Parameters
    ----------
    interior : list of int
        Interior piece ids.
    frames : list of list of int
        Each puzzle's frame pieces, in cycle order.
    corners : set of int
        The corner pieces (their runs give each frame's interior cells).
    cost : PairCost
    cand : Candidates
    depth : int
        Candidates per side looked at in the second pass.
    alone : list of int
        Frame pieces in no frame: their puzzle is none of these (a puzzle whose frame is not whole), and the
        pieces that mate them best go to none too.

    Returns
    -------
    dict
        Piece id -> puzzle index, for the interior pieces that reach a frame.
    """
    label = {p: -1 for p in alone} | {p: k for k, fr in enumerate(frames) for p in fr}
    left = set(interior)
    for d in (1, depth):
        while left:
            new = {}
            for p in sorted(left):
                votes = _votes(p, label, cost, cand, d)
                if votes:
                    (k, top), *rest = votes.most_common(2)
                    if not rest or top > rest[0][1]:
                        new[p] = k
            if not new:
                break
            label.update(new)
            left -= set(new)
    room = [(R - 2) * (C - 2) for R, C in (frame_grid(fr, corners) for fr in frames)]
    free = [cells - sum(label.get(p) == k for p in interior) for k, cells in enumerate(room)]
    for p in (p for p in interior if p not in label):   # reached by no frame: where there is room
        k = max(range(len(frames)), key=lambda k: free[k])
        if free[k] > 0:
            label[p], free[k] = k, free[k] - 1
    return {p: label[p] for p in interior if label.get(p, -1) >= 0}
