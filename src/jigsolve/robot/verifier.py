"""The simulated robot as a verifier of the verification loop (Burdea & Wolfson, Fig. 1): robot uses verify."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..verify.protocol import Mating, Verdict
from .experiments import SweepConfig, mate, moved, random_pose_error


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

    def _placed(self, pid: int, pose: np.ndarray, mm_per_px: float) -> np.ndarray:
        """The piece's outline where the solution puts it, mm."""
        pts = np.asarray(self.outlines_px[pid], float)
        return (pts @ pose[:, :2].T + pose[:, 2]) * mm_per_px

    def verify(self, mating: Mating) -> Verdict:
        """Mate the two pieces in simulation, as posed, with a random robot error; the sensed verdict."""
        if mating.fixed not in self.outlines_px or mating.moving not in self.outlines_px:
            return Verdict.UNDECIDABLE

        def placed(pid, pose):
            return self._placed(pid, pose, mating.mm_per_px)

        rng = np.random.default_rng([self.seed, self.calls])
        self.calls += 1
        err = random_pose_error(rng, self.error_mm, self.error_deg)
        try:
            att = mate(placed(mating.fixed, mating.fixed_pose), placed(mating.moving, mating.moving_pose), err,
                       self.config or SweepConfig(), seed=int(rng.integers(1 << 31)))
        except ValueError:  # an outline the scene cannot build (e.g. it self-intersects where placed)
            return Verdict.UNDECIDABLE
        return att.verdict


@dataclass
class ClosedChainVerifier(RobotVerifier):
    """The simulated robot puts each piece into the place its placed neighbours leave together, as the
    paper's four-piece assembly puts the fourth piece into the corner between two (III-C): a wrong piece
    that fits each neighbour alone rarely fits both at once.

    :meth:`verify_group` is what the verification loop calls for a piece and the matings with its left and
    upper neighbours; :meth:`verify` (one mating) is the pair test of :class:`RobotVerifier`.  The neighbours
    lie where the robot left them (``world``, the simulated table), not where the solution planned them, so
    that their errors add up along the chain as on a real table (the appendix); a piece not put down yet lies
    where the solution puts it.
    """

    group_strategy: str = "tilted"   # the fourth piece's strategy of the four-piece assembly
    world: dict = field(default_factory=dict, init=False)   # piece -> its outline (mm) where the robot left it

    def verify_group(self, matings: list[Mating]) -> tuple[list[Verdict], bool]:
        """Mate one piece with all its given neighbours at once; where that fails, each pair alone.

        Parameters
        ----------
        matings : list of Mating
            The same moving piece, each with another fixed neighbour, posed by the global solution.

        Returns
        -------
        (verdicts, together)
            One verdict per mating, and whether the piece went in between all of them at once.  Failed
            together but fitting each alone, the matings are UNDECIDABLE: one of them is wrong, the robot
            cannot tell which.
        """
        if any(m.fixed not in self.outlines_px for m in matings) or matings[0].moving not in self.outlines_px:
            return [Verdict.UNDECIDABLE] * len(matings), False
        m0 = matings[0]
        fixed = [self.world.get(m.fixed, self._placed(m.fixed, m.fixed_pose, m.mm_per_px)) for m in matings]
        aim = self._placed(m0.moving, m0.moving_pose, m0.mm_per_px)
        rng = np.random.default_rng([self.seed, self.calls])
        self.calls += 1
        err = random_pose_error(rng, self.error_mm, self.error_deg)
        cfg = self.config or SweepConfig()
        cfg = replace(cfg, strategy=self.group_strategy) if len(fixed) > 1 else cfg
        try:
            att = mate(fixed if len(fixed) > 1 else fixed[0], aim, err, cfg, seed=int(rng.integers(1 << 31)))
        except ValueError:
            return [Verdict.UNDECIDABLE] * len(matings), False
        if att.verdict == Verdict.CORRECT:   # it stays where it went down (the simulator's state, not a sensor)
            self.world[m0.moving] = moved(aim, att.truth.get("p2_motion", (0.0, 0.0, 0.0)))
            return [Verdict.CORRECT] * len(matings), True
        if len(matings) == 1:
            return [att.verdict], False
        alone = [self.verify(m) for m in matings]
        return [Verdict.INCORRECT if v == Verdict.INCORRECT else Verdict.UNDECIDABLE for v in alone], False
