"""The verification feedback loop (Burdea & Wolfson, Fig. 1).

Solve; verify the matings of the proposed *global* solution; feed the
verdicts back into the score matrix (correct: 0, and "almost infinity" for
the rest of that row and column; incorrect: "almost infinity"); solve again,
until every mating of the solution is verified correct, the solver proposes
no mating it has not tried, or the rounds run out.  Matching runs once; only
the global assembly is repeated.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from ..assemble import AssemblyConfig, assemble
from ..assemble.interior import adjacent_matings, total_cost
from ..assemble.sides import BIG, PairCost
from ..match import all_pairs
from ..model import Piece
from .protocol import Mating, Verdict, Verifier
from ..config import check_numbers


@dataclass(frozen=True)
class LoopConfig:
    """The loop of Fig. 1: at most ``max_rounds`` rounds; ``cell_mm``, a grid cell's physical size for the
    verifier; ``doubt_factor``: a verifier that checks a piece with all its neighbours at once (``verify_group``)
    and finds it fits each alone but not all together leaves those matings undecided, their scores times this
    (not almost infinity: all but one may be right), so that the next round can try another piece there."""

    max_rounds: int = 6
    cell_mm: float = 25.0   # physical size of a grid cell, for the verifier
    doubt_factor: float = 3.0

    def __post_init__(self) -> None:
        check_numbers(self, at_least_one=("max_rounds",), positive=("cell_mm", "doubt_factor"))


@dataclass(frozen=True)
class LoopRound:
    """One round of the loop: how many matings its solution has, how many were verified, with what verdicts."""

    round: int
    matings: int        # matings in this round's solution
    verified: int       # of them, newly verified this round
    correct: int        # of the new ones
    incorrect: int
    undecidable: int
    all_correct: bool   # every mating of this round's solution verified correct
    cost: float = 0.0   # the round's solution's total mating cost as solved (verified: 0, rejected: almost infinity)
    changed: int = 0    # cells whose piece differs from the round before's
    checked: tuple = ()  # each newly verified mating: (piece, side, piece, side, verdict)


@dataclass
class LoopResult:
    """The loop's end: the last assembly and every round."""

    assembly: object                         # the last round's Assembly
    rounds: list[LoopRound] = field(default_factory=list)
    verdicts: dict = field(default_factory=dict)   # ((piece, side), (piece, side)) -> Verdict
    solutions: list = field(default_factory=list)  # each round's solution, before its verdicts


def solution_matings(cells: dict) -> list[tuple[tuple[int, int], tuple[int, int], int]]:
    """The solution's matings: ((piece, side), (piece, side), direction) for each right and lower neighbour,
    in row-major order.

    Parameters
    ----------
    cells : dict
        (row, col) -> (piece, orientation).

    Returns
    -------
    list of ((piece, side), (piece, side), direction)
    """
    return list(adjacent_matings(dict(sorted(cells.items()))))


def _key(a, b):
    return (a, b) if a <= b else (b, a)


def verification_loop(pieces: list[Piece], verifier: Verifier, cfg: AssemblyConfig = AssemblyConfig(),
                      loop: LoopConfig = LoopConfig(), workers: int = 1, progress=None, rejected: tuple = (),
                      stats: dict | None = None) -> LoopResult:
    """Solve, verify the global solution's matings, feed the verdicts back, solve again (Fig. 1).

    Parameters
    ----------
    pieces : list of Piece
    verifier : Verifier
        Tries a :class:`Mating` and answers a :class:`Verdict`.
    cfg : AssemblyConfig
        The global assembly solved in every round.
    loop : LoopConfig
        How many rounds, and how verdicts change the score matrix.
    workers : int
        Threads for the all-pairs matching.
    progress : callable, optional
        ``progress(round, done, total)`` per verified mating.
    rejected, stats
        Carried into each round's solution (the vision stage's).

    Returns
    -------
    LoopResult
        The last round's assembly, every round, and every verdict given.
    """
    cand = all_pairs(pieces, cfg.match, workers=workers)
    cost = PairCost(pieces, cand)
    result = LoopResult(None)
    before: list[dict] = []
    for k in range(loop.max_rounds):
        asm = assemble(pieces, cfg, workers=workers, matching=(cand, cost), rejected=rejected, stats=stats)
        result.assembly = asm
        grids = asm.grids or ([asm.cells] if asm.cells is not None else [])
        if not grids or not asm.solution.puzzles:
            break
        result.solutions.append(asm.solution)
        rnd = _verify_round(k + 1, asm, grids, verifier, cost, loop, result.verdicts, progress)
        result.rounds.append(replace(rnd, changed=_changed(before, grids)))
        before = grids
        if rnd.all_correct or not rnd.verified:
            break
    else:
        # Rounds ran out: solve once more with the last feedback (its new matings are unverified).
        result.assembly = assemble(pieces, cfg, workers=workers, matching=(cand, cost), rejected=rejected,
                                   stats=stats)
    return result


def _changed(before: list[dict], grids: list[dict]) -> int:
    """Cells whose piece differs between two rounds' grids (all of them in the first round)."""
    out = 0
    for k, cells in enumerate(grids):
        old = before[k] if k < len(before) else {}
        out += sum(old.get(rc, (None,))[0] != pid for rc, (pid, _) in cells.items())
    return out


def _verify_round(k: int, asm, grids: list[dict], verifier: Verifier, cost: PairCost, loop: LoopConfig,
                  verdicts: dict, progress) -> LoopRound:
    """Verify the matings of one round's global solution not verified before; feed each verdict back."""
    poses = {pl.piece: pl.transform for pz in asm.solution.puzzles for pl in pz.placements}
    pitch = float(asm.solution.stats.get("assembly", {}).get("pitch_px") or 1.0)
    matings = [m for cells in grids for m in solution_matings(cells)]
    verify_group = getattr(verifier, "verify_group", None)   # a piece with all its neighbours at once
    new = [m for m in matings if _key(m[0], m[1]) not in verdicts
           or (verify_group is not None and verdicts[_key(m[0], m[1])] == Verdict.UNDECIDABLE)]
    total = sum(total_cost(cells, cost) for cells in grids)   # as solved, before this round's verdicts
    counts = {v: 0 for v in Verdict}
    checked = []

    def mating(a, b):
        return Mating(a[0], b[0], a[1], b[1], poses[a[0]], poses[b[0]], loop.cell_mm / pitch)

    results = []
    if verify_group is not None:   # each piece with its left and upper neighbours at once
        pieces = list(dict.fromkeys(b[0] for _, b, _ in new))
        groups = [[(a, b) for a, b, _ in matings if b[0] == p] for p in pieces]
        for i, group in enumerate(groups):
            found, together = verify_group([mating(a, b) for a, b in group])
            results += [(a, b, v, together) for (a, b), v in zip(group, found)]
            if progress:
                progress(k, i + 1, len(groups))
    else:
        for i, (a, b, _) in enumerate(new):
            results.append((a, b, verifier.verify(mating(a, b)), True))
            if progress:
                progress(k, i + 1, len(new))
    for a, b, v, together in results:
        if verdicts.get(_key(a, b)) == Verdict.CORRECT:
            continue   # verified before, checked again with a new neighbour
        verdicts[_key(a, b)] = v
        counts[v] += 1
        checked.append((a[0], a[1], b[0], b[1], v.value))
        if v == Verdict.CORRECT:
            cost.confirm(a, b)
        elif v == Verdict.INCORRECT:
            cost.reject(a, b)
        elif not together:
            cost.set(a, b, min(BIG / 2, cost(a, b) * loop.doubt_factor))
    all_correct = all(verdicts[_key(a, b)] == Verdict.CORRECT for a, b, _ in matings)
    return LoopRound(k, len(matings), len(new), counts[Verdict.CORRECT], counts[Verdict.INCORRECT],
                     counts[Verdict.UNDECIDABLE], all_correct, round(float(total), 6), 0, tuple(checked))
