"""What a verifier is (Burdea & Wolfson, Fig. 1).

The solver proposes the matings of its global solution; a verifier (a robot,
a person, a simulation) tries each and answers correct, incorrect or
undecidable.  The feedback loop (:mod:`jigsolve.verify.loop`) then sets the
mating's score to 0 (correct, with "almost infinity" for every other mating of
its two sides) or to "almost infinity" (incorrect) and solves again.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Protocol

import numpy as np


class Verdict(str, Enum):
    """A verifier's answer about one mating."""

    CORRECT = "correct"
    INCORRECT = "incorrect"
    UNDECIDABLE = "undecidable"


@dataclass(frozen=True, eq=False)
class Mating:
    """A proposed mating: two pieces and where the solution puts each.

    ``fixed_pose`` and ``moving_pose`` (2 x 3) map each piece's scan pixels
    into the assembled picture (the solution's placements); ``fixed_side`` and
    ``moving_side`` are the sides (front view) the solution mates;
    ``mm_per_px`` scales the assembled picture to the physical puzzle.
    """

    fixed: int
    moving: int
    fixed_side: int
    moving_side: int
    fixed_pose: np.ndarray
    moving_pose: np.ndarray
    mm_per_px: float = 0.1


class Verifier(Protocol):
    """Anything that can judge a mating (the robot, an oracle, a person)."""

    def verify(self, mating: Mating) -> Verdict:
        """Attempt the mating; decide from what the verifier senses, never from ground truth.

        Parameters
        ----------
        mating : Mating
            The two sides and the poses the global solution gives them.

        Returns
        -------
        Verdict
            CORRECT, INCORRECT or UNDECIDABLE.
        """
        ...


class GroupVerifier(Verifier, Protocol):
    """A verifier that also judges one piece against all its placed neighbours at once (the paper's
    four-piece assembly): the loop then hands it each piece with the matings to its left and upper
    neighbours."""

    def verify_group(self, matings: list[Mating]) -> tuple[list[Verdict], bool]:
        """Attempt the piece with every neighbour at once.

        Parameters
        ----------
        matings : list of Mating
            One moving piece, each with another fixed neighbour.

        Returns
        -------
        (verdicts, together)
            A verdict per mating, and whether the piece fitted all of them at once.
        """
        ...
