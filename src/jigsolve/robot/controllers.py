"""Force-guided moves of the Cartesian robot (Burdea & Wolfson, III-B).

Implemented: raw positioning over the proposed pose and the guarded move
down until the finger force shows contact.  Where the contact happens tells
a mating that went in (the piece reaches the table) from one blocked by the
fixed piece (the piece rests on it).  The decision reads only the sensed
finger force (with a noise model) and the robot's own joint encoders; the
simulator's ground truth goes into a separate field it never reads.

Not yet implemented (issue #7): the transition moves along P1G1 that remove
translation error, the tilted fine assembly with the elbow-hit rotation
correction, and the pitch axis.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from ..verify.protocol import Verdict
from .scene import SceneConfig, pair_scene_xml


class SimulationUnstable(RuntimeError):
    """The physics diverged (NaN or exploding state): no verdict can be given."""


@dataclass(frozen=True)
class GuardedMoveConfig:
    """The guarded move down; lengths in mm, forces in N, times in s."""

    start_gap_mm: float = 1.5        # P2's underside above P1's top at the start
    speed_mm_s: float = 20.0         # descent speed
    settle_s: float = 0.08           # hold time before taring the sensor
    contact_force_n: float = 0.05    # rise of the upward finger force that counts as contact
    force_noise_n: float = 0.005     # standard deviation of the sensor noise
    seated_fraction: float = 0.35    # contact below this fraction of the thickness: the piece went in
    blocked_fraction: float = 0.75   # contact above it: the piece rests on P1


@dataclass(frozen=True)
class Attempt:
    """One mating attempt: the verdict from sensing, and, apart, what the simulator knows."""

    verdict: Verdict
    contact_height_mm: float | None          # from the z encoder at contact
    trace: dict = field(repr=False)          # time, commanded z, sensed force (N), encoder z (mm)
    truth: dict = field(default_factory=dict)  # simulator state; never read by the decision


def simulator_truth(data) -> dict:
    """What the simulator knows of the pieces (mm); kept beside the verdict, never used to reach it."""
    return {"p2_bottom_mm": float(data.body("p2").xpos[2] * 1e3), "p1_z_mm": float(data.body("p1").xpos[2] * 1e3),
            "max_penetration_mm": float(max([-c.dist for c in data.contact[: data.ncon]], default=0.0) * 1e3)}


def attempt_mating(fixed_mm: np.ndarray, moving_mm: np.ndarray, error: tuple[float, float, float] = (0.0, 0.0, 0.0),
                   scene: SceneConfig = SceneConfig(), move: GuardedMoveConfig = GuardedMoveConfig(),
                   seed: int = 0) -> Attempt:
    """Bring P2 (``moving_mm``, placed as proposed) down onto the table beside P1 (``fixed_mm``).

    Parameters
    ----------
    fixed_mm, moving_mm : ndarray (n, 2)
        Outlines in mm, both in P1's frame: ``moving_mm`` where the proposed
        pose puts P2.
    error : (dx_mm, dy_mm, dyaw_deg)
        Positioning error of the robot on top of the proposed pose (about P2's
        centre of gravity, where the gripper holds it).
    seed : int
        Seed of the sensor noise; the same seed gives the same trace.

    Returns
    -------
    Attempt
    """
    xml, _ = pair_scene_xml(fixed_mm, moving_mm, scene)
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(seed)
    t = scene.thickness_mm * 1e-3
    p1 = model.body("p1").id
    f_adr = model.sensor("finger_force").adr[0]
    z_adr = model.sensor("enc_z").adr[0]
    target = np.array([error[0] * 1e-3, error[1] * 1e-3, t + move.start_gap_mm * 1e-3, np.deg2rad(error[2])])
    data.qpos[model.joint("x").qposadr[0]] = target[0]
    data.qpos[model.joint("y").qposadr[0]] = target[1]
    data.qpos[model.joint("z").qposadr[0]] = target[2]
    data.qpos[model.joint("yaw").qposadr[0]] = target[3]
    data.ctrl[:] = target
    mujoco.mj_forward(model, data)

    def step():
        data.xfrc_applied[p1, 2] = -scene.magnet_n   # the magnet holding P1 down (III-A)
        mujoco.mj_step(model, data)
        if not np.isfinite(data.qpos).all() or np.abs(data.qvel).max() > 1e3:
            raise SimulationUnstable(f"simulation diverged at t = {data.time:.4f} s")

    def sensed_fz() -> float:
        # Force on the piece from the gripper, in the site frame (z up): weight held plus contact.
        return float(data.sensordata[f_adr + 2]) + rng.normal(0.0, move.force_noise_n)

    for _ in range(int(move.settle_s / scene.timestep)):
        step()
    tare = np.mean([sensed_fz() for _ in range(20)])
    times, zc, fz, enc = [], [], [], []
    z_cmd = target[2]
    contact = None
    z_end = -0.5e-3  # command a little below the table: the servo presses, the contact shows
    dz = move.speed_mm_s * 1e-3 * scene.timestep
    while z_cmd > z_end:
        z_cmd -= dz
        data.ctrl[2] = z_cmd
        step()
        f = sensed_fz() - tare
        times.append(data.time)
        zc.append(z_cmd * 1e3)
        fz.append(f)
        enc.append(float(data.sensordata[z_adr]) * 1e3)
        # Contact: the gripper's pull on the piece changes as something below takes its weight.
        if abs(f) > move.contact_force_n:
            contact = enc[-1]
            break
    trace = {"t": np.array(times), "z_cmd_mm": np.array(zc), "fz_n": np.array(fz), "z_enc_mm": np.array(enc)}
    truth = simulator_truth(data)
    if contact is None:
        return Attempt(Verdict.UNDECIDABLE, None, trace, truth)
    h = contact / scene.thickness_mm
    if h < move.seated_fraction:
        verdict = Verdict.CORRECT
    elif h > move.blocked_fraction:
        verdict = Verdict.INCORRECT
    else:
        verdict = Verdict.UNDECIDABLE
    return Attempt(verdict, contact, trace, truth)
