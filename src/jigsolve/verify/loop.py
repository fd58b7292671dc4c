"""The verification feedback loop (Burdea & Wolfson, Fig. 1).

Solve; verify the matings of the proposed *global* solution; feed the
verdicts back into the score matrix (correct: 0, and "almost infinity" for
the rest of that row and column; incorrect: "almost infinity"); solve again,
until every mating of the solution is verified correct, the solver proposes
no mating it has not tried, or the rounds run out.  Matching runs once; only
the global assembly is repeated.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..assemble import AssemblyConfig, assemble
from ..assemble.interior import adjacent_matings
from ..assemble.sides import PairCost
from ..match import all_pairs
from ..model import Piece
from .protocol import Mating, Verdict, Verifier
from ..config import check_numbers


@dataclass(frozen=True)
class LoopConfig:
    """The loop of Fig. 1: at most ``max_rounds`` rounds; ``cell_mm``, a grid cell's physical size for the
    verifier."""

    max_rounds: int = 6
    cell_mm: float = 25.0   # physical size of a grid cell, for the verifier

    def __post_init__(self) -> None:
        check_numbers(self, at_least_one=("max_rounds",), positive=("cell_mm",))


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


@dataclass
class LoopResult:
    """The loop's end: the last assembly and every round."""

    assembly: object                         # the last round's Assembly
    rounds: list[LoopRound] = field(default_factory=list)
    verdicts: dict = field(default_factory=dict)   # ((piece, side), (piece, side)) -> Verdict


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
                      loop: LoopConfig = LoopConfig(), workers: int = 1, progress=None) -> LoopResult:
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

    Returns
    -------
    LoopResult
        The last round's assembly, every round, and every verdict given.
    """
    cand = all_pairs(pieces, cfg.match, workers=workers)
    cost = PairCost(pieces, cand)
    result = LoopResult(None)
    for k in range(loop.max_rounds):
        asm = assemble(pieces, cfg, workers=workers, matching=(cand, cost))
        result.assembly = asm
        if asm.cells is None or not asm.solution.puzzles:
            break
        poses = {pl.piece: pl.transform for pl in asm.solution.puzzles[0].placements}
        pitch = float(asm.solution.stats.get("assembly", {}).get("pitch_px") or 1.0)
        matings = solution_matings(asm.cells)
        new = [m for m in matings if _key(m[0], m[1]) not in result.verdicts]
        counts = {v: 0 for v in Verdict}
        for i, (a, b, _) in enumerate(new):
            v = verifier.verify(Mating(a[0], b[0], a[1], b[1], poses[a[0]], poses[b[0]], loop.cell_mm / pitch))
            result.verdicts[_key(a, b)] = v
            counts[v] += 1
            if v == Verdict.CORRECT:
                cost.confirm(a, b)
            elif v == Verdict.INCORRECT:
                cost.reject(a, b)
            if progress:
                progress(k + 1, i + 1, len(new))
        all_correct = all(result.verdicts[_key(a, b)] == Verdict.CORRECT for a, b, _ in matings)
        result.rounds.append(LoopRound(k + 1, len(matings), len(new), counts[Verdict.CORRECT],
                                       counts[Verdict.INCORRECT], counts[Verdict.UNDECIDABLE], all_correct))
        if all_correct or not new:
            break
    else:
        # Rounds ran out: solve once more with the last feedback (its new matings are unverified).
        result.assembly = assemble(pieces, cfg, workers=workers, matching=(cand, cost))
    return result
