"""Robot experiments (Burdea & Wolfson, III-B): success against rotation error, beside the geometric bound."""

from __future__ import annotations

from typing import Any

from dataclasses import dataclass, field, replace

import numpy as np
import shapely
from shapely import affinity

from ..synth.cut import Cut, CutConfig
from ..verify.protocol import Verdict
from .controllers import (FineAssemblyConfig, GuardedMoveConfig, SimulationUnstable, TransitionConfig, attempt_mating,
                          fine_mating, search_mating)
from .scene import SceneConfig, check_outline


STRATEGIES = ("guarded", "transition", "tilted", "fine")


@dataclass(frozen=True)
class SweepConfig:
    """The rotation-error experiment: a mating pair of pieces cut by the generator."""

    cell_mm: float = 25.0              # grid cell of the cut, mm (the piece size without tabs)
    cut_seed: int = 0
    samples: int = 60                  # outline points per side
    translation_residual_mm: float = 0.3    # radius of the random translation error added to each trial
    strategy: str = "transition"       # "guarded" (the guarded move alone), "transition" (then transition moves)
                                       # "tilted" (transition moves with P2 tilted, its edge nearest P1 down)
                                       # or "fine" (then rotation correction by elbow hits, transition again)
    tilt_deg: float = 3.0              # the pitch of the tilted approach
    scene: SceneConfig = field(default_factory=SceneConfig)
    move: GuardedMoveConfig = field(default_factory=GuardedMoveConfig)
    transition: TransitionConfig = field(default_factory=TransitionConfig)
    fine: FineAssemblyConfig = field(default_factory=FineAssemblyConfig)

    def __post_init__(self) -> None:
        if not (np.isfinite(self.cell_mm) and 5 <= self.cell_mm <= 200):
            raise ValueError(f"cell_mm must be 5 to 200 mm, got {self.cell_mm}")
        if self.strategy not in STRATEGIES:
            raise ValueError(f"unknown strategy {self.strategy!r}; choose from {', '.join(STRATEGIES)}")


def mate(fixed_mm: Any, moving_mm: np.ndarray, error, cfg: "SweepConfig", seed: int):
    """One mating attempt with the configured strategy."""
    if cfg.strategy == "guarded":
        return attempt_mating(fixed_mm, moving_mm, error, cfg.scene, cfg.move, seed=seed)
    if cfg.strategy == "tilted":
        return search_mating(fixed_mm, moving_mm, error, cfg.scene, cfg.move,
                             replace(cfg.transition, tilt_deg=cfg.tilt_deg), seed=seed)
    if cfg.strategy == "fine":
        return fine_mating(fixed_mm, moving_mm, error, cfg.scene, cfg.move, cfg.transition, cfg.fine, seed=seed)
    return search_mating(fixed_mm, moving_mm, error, cfg.scene, cfg.move, cfg.transition, seed=seed)


def random_shift(rng: np.random.Generator, radius_mm: float) -> tuple[float, float]:
    """A translation error uniform over a disc of ``radius_mm``."""
    r = radius_mm * np.sqrt(rng.uniform())
    phi = rng.uniform(0, 2 * np.pi)
    return r * np.cos(phi), r * np.sin(phi)


def random_pose_error(rng: np.random.Generator, error_mm: float, error_deg: float) -> tuple[float, float, float]:
    """A robot positioning error: a shift uniform over a disc, a turn uniform within +-``error_deg``."""
    return (*random_shift(rng, error_mm), rng.uniform(-error_deg, error_deg))


def mating_pair(cfg: SweepConfig = SweepConfig()) -> tuple[np.ndarray, np.ndarray]:
    """Outlines (mm, one frame) of two neighbouring pieces of a generated 2 x 2 cut: P1 left, P2 right."""
    cut = Cut(CutConfig(2, 2), np.random.default_rng(cfg.cut_seed))
    return cut.piece_outline(0, 0, cfg.samples) * cfg.cell_mm, cut.piece_outline(0, 1, cfg.samples) * cfg.cell_mm


def fits(fixed_mm: np.ndarray, moving_mm: np.ndarray, yaw_deg: float, shift_mm=(0.0, 0.0),
         clearance_mm: float = 0.3, tol_mm2: float = 1e-6) -> bool:
    """True when P2, turned by ``yaw_deg`` about its centroid and shifted, does not overlap P1 (both shrunk
    by half the clearance, as in the scene)."""
    a = check_outline(fixed_mm, "fixed piece").buffer(-clearance_mm / 2, join_style="mitre")
    b = check_outline(moving_mm, "moving piece").buffer(-clearance_mm / 2, join_style="mitre")
    b = affinity.translate(affinity.rotate(b, yaw_deg, origin="centroid"), *shift_mm)
    return shapely.intersection(a, b).area <= tol_mm2


def geometric_bound(fixed_mm: np.ndarray, moving_mm: np.ndarray, clearance_mm: float = 0.3, sign: int = 1,
                    search_mm: float = 1.0, step_mm: float = 0.05, iters: int = 12) -> float:
    """Largest rotation error (degrees, turning by ``sign``) at which some translation still lets P2 in.

    Bisection on the angle; at each angle a grid of shifts within ``search_mm``
    is tried.  No strategy that moves P2 rigidly in the plane can succeed
    beyond it, so the simulation must never beat it.
    """
    g = np.arange(-search_mm, search_mm + 1e-9, step_mm)
    shifts = [(x, y) for x in g for y in g if x * x + y * y <= search_mm ** 2]

    def any_fit(angle):
        return any(fits(fixed_mm, moving_mm, sign * angle, s, clearance_mm) for s in shifts)

    lo, hi = 0.0, 10.0
    if any_fit(hi):
        return hi
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if any_fit(mid) else (lo, mid)
    return lo


def rotation_sweep(angles_deg: list[float], trials: int = 20, cfg: SweepConfig = SweepConfig(), seed: int = 0,
                   progress=None) -> dict:
    """Success rate of the guarded mating at each injected rotation error.

    Each trial turns P2 by the angle with a random sign and adds a random
    translation within ``cfg.translation_residual_mm``.  Success: the robot's
    own verdict is "correct" (the piece went in).
    """
    bad = [a for a in angles_deg if not (np.isfinite(a) and 0 <= a <= 45)]
    if bad or trials < 1:
        raise ValueError(f"angles must be finite, 0 to 45 degrees, and trials at least 1; got angles {bad}, "
                         f"trials {trials}")
    fixed, moving = mating_pair(cfg)
    rng = np.random.default_rng(seed)
    out = {}
    total = len(angles_deg) * trials
    done = 0
    for a in angles_deg:
        ok = 0
        verdicts = {v.value: 0 for v in Verdict}
        unstable = 0
        for _ in range(trials):
            sign = rng.choice([-1.0, 1.0])
            shift = random_shift(rng, cfg.translation_residual_mm)
            try:
                att = mate(fixed, moving, (*shift, sign * a), cfg, seed=int(rng.integers(1 << 31)))
            except SimulationUnstable:
                unstable += 1   # reported as such, never as a verdict
            else:
                verdicts[att.verdict.value] += 1
                ok += att.verdict == Verdict.CORRECT
            done += 1
            if progress:
                progress(done, total)
        out[a] = {"success_rate": ok / trials, "verdicts": verdicts, "unstable": unstable}
    return out


def moved(outline_mm: np.ndarray, motion: tuple[float, float, float], centre=None) -> np.ndarray:
    """Points turned by motion[2] (rad) about ``centre`` (default: the outline's centroid, where the robot
    holds a piece), then shifted by motion[:2] (mm)."""
    from shapely.geometry import Polygon

    c = np.asarray(Polygon(outline_mm).centroid.coords[0]) if centre is None else np.asarray(centre, float)
    a = motion[2]
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    return (np.asarray(outline_mm, float) - c) @ R.T + c + np.asarray(motion[:2])


def carried(motion: tuple[float, float, float], centre, to_centre) -> tuple[float, float, float]:
    """A piece's rigid motion (dx, dy mm, dyaw rad about ``centre``) as the motion of a piece rigidly joined
    to it, about that piece's ``to_centre``: where a neighbour must go to fit it as it now lies."""
    q = np.asarray(to_centre, float)
    d = moved(q[None], motion, centre=centre)[0] - q   # where the joined piece's centre goes
    return float(d[0]), float(d[1]), float(motion[2])


FOUR_PIECE_PLANS = ("sensed", "vision")


def four_piece_assembly(cfg: SweepConfig = SweepConfig(), error_mm: float = 0.3, error_deg: float = 1.0,
                        seed: int = 0, plan: str = "sensed", fourth_strategy: str | None = "tilted") -> dict:
    """Assemble a 2 x 2 block (III-C, Fig. 15): P2 right of P1, P3 below P1, then P4 into the corner they leave.

    Each piece is mated with every piece placed before it on the table (they
    stay where the previous matings left them), with a random robot error.
    The fourth piece must fit two pieces whose own placement errors add up.
    With ``plan="sensed"`` (Fig. 15's plan) the robot aims P4 at the pose
    that P2 and P3, as its encoders say it left them (each centred in its
    free play by the transition moves), imply for it: the mean of the two;
    with ``plan="vision"`` at P4's pose in the solution, as if P2 and P3 lay
    exactly where planned.  Reported: the misalignment P4 meets (where P2
    and P3 put their common corner with it, from the simulator), the same
    predicted from the encoders, and the appendix's worst-case bound for
    pieces free to move within the clearance.  ``fourth_strategy`` mates P4
    by another strategy than ``cfg.strategy``: by default "tilted", its
    corner nearest P1 going in first (the pitch axis lies across the diagonal
    P1G4); None mates it like the others.
    """
    from shapely.geometry import Polygon

    from .uncertainty import fourth_piece_misfit

    if plan not in FOUR_PIECE_PLANS:
        raise ValueError(f"unknown four-piece plan {plan!r}; choose from {', '.join(FOUR_PIECE_PLANS)}")
    cut = Cut(CutConfig(2, 2), np.random.default_rng(cfg.cut_seed))
    o = {rc: cut.piece_outline(*rc, cfg.samples) * cfg.cell_mm for rc in cut.cells}
    centre = {rc: np.asarray(Polygon(o[rc]).centroid.coords[0]) for rc in o}
    rng = np.random.default_rng(seed)

    placed = [o[(0, 0)]]
    verdicts: list = []
    motions: dict = {}
    sensed: dict = {}
    for rc in [(0, 1), (1, 0), (1, 1)]:
        err = random_pose_error(rng, error_mm, error_deg)
        aim = o[rc]
        if rc == (1, 1) and plan == "sensed":
            # Where P2 and P3 lie, by the encoders, says where P4 must go: the mean of their two answers.
            m = np.mean([carried(sensed[n], centre[n], centre[rc]) for n in ((0, 1), (1, 0))], axis=0)
            aim = moved(o[rc], tuple(m))
        how = replace(cfg, strategy=fourth_strategy) if rc == (1, 1) and fourth_strategy else cfg
        att = mate(placed if len(placed) > 1 else placed[0], aim, err, how, seed=int(rng.integers(1 << 31)))
        verdicts.append(att.verdict.value)
        motions[rc] = att.truth["p2_motion"]   # from the pose it was aimed at
        sensed[rc] = att.placed
        placed.append(moved(aim, motions[rc]))
    # The centre vertex, shared by all four pieces: where P2 and P3 now put it.
    v = cut.piece_corners(1, 1)[0] * cfg.cell_mm

    def carry(rc, motion):
        return moved(v[None], motion, centre=centre[rc])[0]

    misfit = float(np.linalg.norm(carry((0, 1), motions[(0, 1)]) - carry((1, 0), motions[(1, 0)])))
    predicted = float(np.linalg.norm(carry((0, 1), sensed[(0, 1)]) - carry((1, 0), sensed[(1, 0)])))
    clear = cfg.scene.clearance_mm
    bound = fourth_piece_misfit(cfg.cell_mm, clear, 2 * clear / cfg.cell_mm)
    return {"plan": plan, "verdicts": verdicts, "success": all(x == Verdict.CORRECT.value for x in verdicts),
            "corner_misfit_mm": round(misfit, 4), "predicted_misfit_mm": round(predicted, 4),
            "misfit_bound_mm": round(bound, 4)}
