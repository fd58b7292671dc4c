"""Assembling a solved puzzle piece by piece with the simulated robot.

Each piece after the first is mated, at the pose the solution gives it, with
a neighbour placed before it (left, else above), by the configured strategy
and a random robot positioning error; its verdict is recorded.  Each mating
is simulated as a two-piece scene (the neighbour fixed, the new piece held):
the pieces placed earlier are not in the scene, which keeps each simulation
small and leaves out contacts with a third piece.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from ..model import Solution
from ..verify.protocol import Verdict
from .controllers import SimulationUnstable
from .experiments import SweepConfig, mate, random_pose_error


@dataclass(frozen=True)
class MatingResult:
    """One piece's mating in ``robot assemble``: its cell, the neighbour it was mated with, the robot's verdict."""

    piece: int
    row: int
    col: int
    neighbour: int | None      # the piece it was mated with; None for the first piece or one with no placed neighbour
    verdict: Verdict | None
    slides: int = 0
    note: str = ""             # why there is no verdict (e.g. the simulation was unstable)
    motion: tuple = (0.0, 0.0, 0.0)   # where the simulation left the piece, from its proposed pose (for pictures)
    path: np.ndarray | None = field(default=None, repr=False)    # its pose over the simulation (record=True)
    force: np.ndarray | None = field(default=None, repr=False)   # t (s), finger force z (N) (record=True)


def assembled_outlines_mm(solution: Solution, cell_mm: float) -> dict[int, np.ndarray]:
    """Every placed piece's outline moved to its place in the assembled puzzle, in mm (a grid cell = cell_mm)."""
    if not solution.puzzles:
        raise ValueError("the solution places no piece")
    pitch = float(solution.stats.get("assembly", {}).get("pitch_px") or 0.0)
    if pitch <= 0:
        from ..assemble.pose import grid_pitch
        pitch = grid_pitch(list(solution.pieces))
    by_id = {p.id: p for p in solution.pieces}
    out = {}
    for pl in solution.puzzles[0].placements:
        piece = by_id.get(pl.piece)
        if piece is None or piece.outline is None:
            raise ValueError(f"piece {pl.piece}: the solution holds no outline for it")
        pts = np.asarray(piece.outline, float)
        moved = pts @ pl.transform[:, :2].T + pl.transform[:, 2]
        out[pl.piece] = moved * (cell_mm / pitch)
    return out


def assemble_in_simulation(solution: Solution, cfg: SweepConfig = SweepConfig(), max_pieces: int | None = None,
                           error_mm: float = 0.2, error_deg: float = 0.5, seed: int = 0,
                           progress=None, record: bool = False) -> tuple[list[MatingResult], dict[int, np.ndarray]]:
    """Mate the solution's pieces one by one in row-major order; returns the results and the outlines (mm).

    With ``record`` each result keeps its piece's path and the finger force over its simulation, for
    :func:`jigsolve.robot.video.render_video`.
    """
    outlines = assembled_outlines_mm(solution, cfg.cell_mm)
    order = sorted(solution.puzzles[0].placements, key=lambda p: (p.row, p.col))
    if max_pieces is not None:
        order = order[:max_pieces]
    at: dict = {}
    rng = np.random.default_rng(seed)
    results = []
    for k, pl in enumerate(order):
        nb = at.get((pl.row, pl.col - 1), at.get((pl.row - 1, pl.col)))
        if nb is None:
            results.append(MatingResult(pl.piece, pl.row, pl.col, None, None))
        else:
            err = random_pose_error(rng, error_mm, error_deg)
            try:
                att = mate(outlines[nb], outlines[pl.piece], err, cfg, seed=int(rng.integers(1 << 31)))
            except SimulationUnstable as e:
                results.append(MatingResult(pl.piece, pl.row, pl.col, nb, None, 0, f"simulation unstable: {e}"))
            else:
                kept = ({"path": att.truth.get("p2_path"), "force": np.c_[att.trace["t"], att.trace["fz_n"]]}
                        if record else {})
                results.append(MatingResult(pl.piece, pl.row, pl.col, nb, att.verdict, att.slides,
                                            motion=att.truth.get("p2_motion", (0.0, 0.0, 0.0)), **kept))
        at[(pl.row, pl.col)] = pl.piece
        if progress:
            progress(k + 1, len(order))
    return results, outlines


VERDICT_COLOURS = {Verdict.CORRECT: (80, 170, 60), Verdict.INCORRECT: (40, 40, 210),
                   Verdict.UNDECIDABLE: (40, 170, 220), None: (170, 170, 170)}  # BGR


def draw_assembly(results: list[MatingResult], outlines: dict[int, np.ndarray], px_per_mm: float = 8.0,
                  max_px: int = 3000) -> np.ndarray:
    """A top-down drawing of the assembled pieces, each filled by its mating's verdict (BGR image)."""
    pts = np.vstack([outlines[r.piece] for r in results])
    lo, hi = pts.min(axis=0) - 5, pts.max(axis=0) + 5
    scale = min(px_per_mm, max_px / max(float((hi - lo).max()), 1e-9))
    w, h = (np.ceil((hi - lo) * scale)).astype(int) + 1
    img = np.full((h, w, 3), 255, np.uint8)
    for r in results:
        poly = np.round((outlines[r.piece] - lo) * scale).astype(np.int32)
        cv2.fillPoly(img, [poly], VERDICT_COLOURS[r.verdict])
        cv2.polylines(img, [poly], True, (30, 30, 30), 1, cv2.LINE_AA)
        c = poly.mean(axis=0).astype(int)
        cv2.putText(img, str(r.piece), (int(c[0]) - 8, int(c[1]) + 5), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                    (255, 255, 255), 1, cv2.LINE_AA)
    return img


def final_outlines(results: list[MatingResult], outlines: dict[int, np.ndarray]) -> dict[int, np.ndarray]:
    """Each assembled piece's outline where its mating left it in the simulation."""
    from .experiments import moved

    return {r.piece: moved(outlines[r.piece], r.motion) for r in results}
