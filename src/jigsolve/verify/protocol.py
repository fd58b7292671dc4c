"""What a verifier is (Burdea & Wolfson, Fig. 1).

The solver proposes matings of its global solution; a verifier (a robot, a
person, a simulation) tries each and answers correct, incorrect or
undecidable.  The feedback loop then sets the mating's score to 0 (correct)
or "almost infinity" (incorrect) and solves again.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Protocol

import numpy as np


class Verdict(str, Enum):
    CORRECT = "correct"
    INCORRECT = "incorrect"
    UNDECIDABLE = "undecidable"


@dataclass(frozen=True)
class Mating:
    """Two pieces and the proposed pose of ``moving`` relative to ``fixed``.

    ``fixed`` and ``moving`` are outlines (n, 2) in mm in their own frames;
    ``pose`` (2 x 3) maps the moving piece's frame into the fixed piece's.
    """

    fixed: np.ndarray
    moving: np.ndarray
    pose: np.ndarray = field(default_factory=lambda: np.array([[1.0, 0, 0], [0, 1.0, 0]]))


class Verifier(Protocol):
    def verify(self, mating: Mating) -> Verdict:
        """Attempt the mating; decide from what the verifier senses, never from ground truth."""
        ...
