"""The simulated robot as a verifier of the verification loop (Burdea & Wolfson, Fig. 1): robot uses verify."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..verify.protocol import Mating, Verdict
from .experiments import SweepConfig, mate, random_pose_error


@dataclass
class RobotVerifier:
    """The simulated robot tries each mating with the physical pieces.

    ``outlines_px`` are the pieces' true shapes in their scans' pixels (from
    the generator's ground truth, keyed by the solution's piece ids): the
    simulated world is built from them, placed where the solution's poses put
    them, while the robot decides from its sensors only.
    """

    outlines_px: dict[int, np.ndarray]
    config: "SweepConfig | None" = None   # scene, moves and strategy (default: SweepConfig())
    error_mm: float = 0.2
    error_deg: float = 0.5
    seed: int = 0
    calls: int = field(default=0, init=False)

    def verify(self, mating: Mating) -> Verdict:
        if mating.fixed not in self.outlines_px or mating.moving not in self.outlines_px:
            return Verdict.UNDECIDABLE

        def placed(pid, pose):
            pts = np.asarray(self.outlines_px[pid], float)
            return (pts @ pose[:, :2].T + pose[:, 2]) * mating.mm_per_px

        rng = np.random.default_rng([self.seed, self.calls])
        self.calls += 1
        err = random_pose_error(rng, self.error_mm, self.error_deg)
        try:
            att = mate(placed(mating.fixed, mating.fixed_pose), placed(mating.moving, mating.moving_pose), err,
                       self.config or SweepConfig(), seed=int(rng.integers(1 << 31)))
        except ValueError:  # an outline the scene cannot build (e.g. it self-intersects where placed)
            return Verdict.UNDECIDABLE
        return att.verdict
