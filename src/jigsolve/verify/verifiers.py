"""The oracle verifier, from the ground truth, for testing the loop (the robot's is jigsolve.robot.verifier)."""

from __future__ import annotations

import numpy as np

from ..model import Solution
from .protocol import Mating, Verdict


class OracleVerifier:
    """Answers from the ground truth: correct when the two pieces are neighbours there and the solution
    puts one where the truth puts it relative to the other (turn within ``max_turn_deg``, shift within
    ``max_shift`` of a piece's size).  For testing and measuring the feedback loop itself: it reads the
    truth, so it is no sensing verifier."""

    def __init__(self, truth: Solution, to_truth: dict[int, int], max_turn_deg: float = 10.0,
                 max_shift: float = 0.2):
        self.to_truth = to_truth
        self.cell, self.pose = {}, {}
        for k, pz in enumerate(truth.puzzles):
            for pl in pz.placements:
                self.cell[pl.piece] = (k, pl.row, pl.col)
                self.pose[pl.piece] = pl.transform
        self.centre = {p.id: np.asarray(p.outline, float).mean(axis=0) for p in truth.pieces if p.outline is not None}
        sizes = [np.ptp(np.asarray(p.outline, float), axis=0).mean() for p in truth.pieces if p.outline is not None]
        self.size = float(np.median(sizes)) if sizes else 1.0
        self.max_turn, self.max_shift = np.deg2rad(max_turn_deg), max_shift
        self.calls = 0

    @staticmethod
    def _relative(ta: np.ndarray, tb: np.ndarray) -> np.ndarray:
        """inv(tb) o ta: piece a's scan pixels into piece b's scan pixels."""
        A = np.vstack([ta, [0, 0, 1]])
        B = np.vstack([tb, [0, 0, 1]])
        return (np.linalg.inv(B) @ A)[:2]

    def verify(self, mating: Mating) -> Verdict:
        """Judge the mating by the ground truth: both pieces neighbours there, turned and shifted alike.

        Parameters
        ----------
        mating : Mating
            The two sides and the poses the global solution gives them.

        Returns
        -------
        Verdict
            CORRECT, INCORRECT or UNDECIDABLE.
        """
        self.calls += 1
        a, b = self.to_truth.get(mating.fixed), self.to_truth.get(mating.moving)
        if a is None or b is None or a not in self.cell or b not in self.cell:
            return Verdict.UNDECIDABLE
        (ka, ra, ca), (kb, rb, cb) = self.cell[a], self.cell[b]
        if ka != kb or abs(ra - rb) + abs(ca - cb) != 1:
            return Verdict.INCORRECT
        sol = self._relative(mating.fixed_pose, mating.moving_pose)
        tru = self._relative(self.pose[a], self.pose[b])
        turn = np.arctan2(sol[1, 0], sol[0, 0]) - np.arctan2(tru[1, 0], tru[0, 0])
        turn = abs((turn + np.pi) % (2 * np.pi) - np.pi)
        # where each puts piece a's centre, in b's scan pixels
        c = np.append(self.centre.get(a, np.zeros(2)), 1.0)
        shift = float(np.linalg.norm(sol @ c - tru @ c))
        ok = turn < self.max_turn and shift < self.max_shift * self.size
        return Verdict.CORRECT if ok else Verdict.INCORRECT
