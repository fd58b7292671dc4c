"""Force-guided moves of the Cartesian robot (Burdea & Wolfson, III-B).

Two strategies, both deciding from the sensed finger force (with a noise
model) and the robot's own joint encoders only; the simulator's ground truth
goes into a separate field that is never read by a decision:

- :func:`attempt_mating`: raw positioning over the proposed pose and a guarded
  move down until the finger force shows contact.  Contact near the fixed
  piece's top: it is blocked.  Contact near the table: the piece went down,
  and a pull away from P1 tells a mated piece (it resists: the tab is held by
  the blank's neck) from one that merely lies beside P1.
- :func:`search_mating`: when the guarded move is blocked, transition moves
  remove the translation error.  The robot presses P2 lightly on P1's top and
  slides it along P1G1 (away from P1's centre of gravity) until contact with
  P1's top is lost and P2 drops; a piece that dropped into its place interlocks,
  so pulling it on away from P1 meets a rising force, while one that dropped
  beside P1 slides on freely.  Slides are repeated at lateral offsets across
  P1G1 (0, +d, -d, +2d, ...) until one interlocks.  Once in, P2 is slid
  each way along P1G1 and across it until a wall of P1 stops it (edges 1 to
  4) and left midway (:func:`centre_between_edges`); a piece that meets no
  wall some way is not held by P1 after all.

  With ``TransitionConfig.tilt_deg`` the slides are made with P2 pitched, its
  edge nearest P1 down, and tilted back to level once it drops (III-B's tilted
  approach).
- :func:`fine_mating`: when the transition moves fail, fine assembly turns P2
  against the elbow hit that the torque about P1G1 shows, then the
  transition moves again.
"""

from __future__ import annotations

from typing import Any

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
class TransitionConfig:
    """The transition moves of :func:`search_mating`; lengths in mm, forces in N."""

    press_mm: float = 0.5            # z commanded this far below the contact: a light press (kp_z x press)
    back_mm: float = 0.6             # each slide starts this far towards P1 from the proposed pose
    slide_mm: float = 2.5            # and goes at most this far away from P1
    speed_mm_s: float = 10.0
    lateral_step_mm: float = 0.1     # offsets across P1G1 between slides
    lateral_range_mm: float = 0.6    # largest offset tried
    pull_mm: float = 0.4             # after a drop, pull on this far away from P1
    interlock_force_n: float = 0.08  # resistance to the pull that means interlocked
    home_fraction: float = 0.1       # after a drop, the z encoder must show the piece this near the table
    tilt_deg: float = 0.0            # pitch P2 this much, its edge nearest P1 down, for each slide (III-B's tilted
                                     # approach), and tilt back once it drops; 0: level
    tilt_back_s: float = 0.06        # time taken to tilt back, pressing lightly
    centre: bool = True              # once mated, find the edges of P2's free play (edges 1, 2 along P1G1, 3, 4
                                     # across it) and leave P2 midway between each pair
    centre_lift_mm: float = 0.8      # z commanded this far above the encoder while centring: the servo then
                                     # carries the piece and the links (their sag is about 0.5 mm), so the table's
                                     # friction goes and only the walls of P1 resist
    centre_search_mm: float = 1.2    # how far to look for each edge (the free play along P1G1 of the generator's
                                     # 25 mm pieces measured up to 0.77 mm)
    centre_speed_mm_s: float = 5.0
    centre_force_n: float = 0.03     # the force against the motion that means a wall (6 x the sensor noise)


@dataclass(frozen=True)
class FineAssemblyConfig:
    """Rotation correction by elbow hits (:func:`fine_mating`); angles in degrees, torques in N mm."""

    press_mm: float = 0.5             # z commanded this far below the contact while the torque is read
    elbow_torque_nmm: float = 0.4     # |torque about P1G1| above this: an elbow rests on P1, on that side
    turn_step_deg: float = 1.0        # yaw turned per elbow hit
    max_turn_deg: float = 6.0         # at most this much turned in all (a wrong mating must not be forced)
    settle_s: float = 0.03


@dataclass(frozen=True)
class Attempt:
    """One mating attempt: the verdict from sensing, and, apart, what the simulator knows."""

    verdict: Verdict
    contact_height_mm: float | None          # from the z encoder at contact
    trace: dict = field(repr=False)          # time, commanded z, sensed force (N), encoder z (mm)
    truth: dict = field(default_factory=dict)  # simulator state; never read by the decision
    slides: int = 0                          # transition slides made (search_mating)
    turned_deg: float = 0.0                  # yaw turned by elbow hits (fine_mating)
    edges_mm: tuple = ()                     # the edges of the free play found by the centring: ((e1, e2), (e3, e4)),
                                             # encoder positions along P1G1 and across it (None: not found)
    placed: tuple = (0.0, 0.0, 0.0)          # where the robot left P2, from its encoders: (dx, dy) mm and dyaw rad
                                             # from the proposed pose (what the robot knows, for planning the next)


def simulator_truth(sim: "PairSim") -> dict:
    """What the simulator knows of the pieces (mm, rad); kept beside the verdict, never used to reach it.

    ``p2_motion`` is the rigid motion (dx, dy, dyaw about P2's centroid) from the pose it was proposed at
    to where P2 now is: the world after the attempt, from which the next scene of a chain is built.
    ``p2_path`` is P2's pose at each trace entry, (n, 8): t (s), shift x, y (mm) from the proposed pose, underside
    height (mm), orientation quaternion (w, x, y, z); for pictures of the attempt (:mod:`jigsolve.robot.video`).
    """
    data, model = sim.data, sim.model
    b = data.body("p2")
    c2 = model.body_pos[model.body("rx").id]
    return {"p2_bottom_mm": float(b.xpos[2] * 1e3), "p1_z_mm": float(data.body("p1").xpos[2] * 1e3),
            "max_penetration_mm": float(max([-c.dist for c in data.contact[: data.ncon]], default=0.0) * 1e3),
            "p2_motion": (float((b.xpos[0] - c2[0]) * 1e3), float((b.xpos[1] - c2[1]) * 1e3),
                          float(np.arctan2(b.xmat[3], b.xmat[0]))),
            "p2_path": _poses(np.array(sim.path + [(data.time, *sim.encoders())], float), sim._pitch_axis)}


def _poses(enc: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """P2's poses from the robot's joints (t, x, y, z mm, yaw, pitch rad): t, shift x, y, height, quaternion.

    P2 hangs from the slides, turned by the wrist's pitch about ``axis`` and then by its yaw (scene._robot_xml).
    """
    yaw, pitch = enc[:, 4], enc[:, 5]
    pw, px, py = np.cos(pitch / 2), axis[0] * np.sin(pitch / 2), axis[1] * np.sin(pitch / 2)
    yw, yz = np.cos(yaw / 2), np.sin(yaw / 2)
    quat = np.c_[pw * yw, px * yw + py * yz, py * yw - px * yz, pw * yz]   # (pitch) * (yaw), Hamilton product
    return np.c_[enc[:, :4], quat]


class PairSim:
    """The two-piece scene with the robot's motion primitives; positions in mm and radians, forces in N.

    Only :meth:`force` (the finger force-torque sensor, with noise) and
    :meth:`encoders` (the robot's joints) are senses; everything else the
    robot does is command.
    """

    def __init__(self, fixed_mm: np.ndarray, moving_mm: np.ndarray, scene: SceneConfig, move: GuardedMoveConfig,
                 seed: int):
        # The scene is built about P1's centre of gravity: where the puzzle lies on the table does not matter.
        fixed_list = [fixed_mm] if np.asarray(fixed_mm[0]).ndim == 1 else list(fixed_mm)
        origin = np.asarray(fixed_list[0], float).mean(axis=0)
        fixed_list = [np.asarray(f, float) - origin for f in fixed_list]
        reach = float(np.abs(np.vstack(fixed_list + [np.asarray(moving_mm, float) - origin])).max())
        if reach > scene.reach_mm:
            raise ValueError(f"a piece lies {reach:.0f} mm from the fixed piece, outside the robot's work envelope "
                             f"of +-{scene.reach_mm:g} mm")
        # The wrist's pitch axis lies across P1G1, so that a pitch tilts P2's edge nearest P1 down (III-B).
        u = _away_from(fixed_list, np.asarray(moving_mm, float) - origin)
        self._pitch_axis = np.array([u[1], -u[0], 0.0])
        m = np.asarray(moving_mm, float) - origin
        self.reach_mm = float(np.linalg.norm(m - m.mean(axis=0), axis=1).max())   # P2's farthest point from G2
        xml, _ = pair_scene_xml(fixed_list, np.asarray(moving_mm, float) - origin, scene,
                                pitch_axis=tuple(self._pitch_axis[:2]))
        self.model = mujoco.MjModel.from_xml_string(xml)
        self.data = mujoco.MjData(self.model)
        self.scene, self.move = scene, move
        self.rng = np.random.default_rng(seed)
        self.t_mm = scene.thickness_mm
        self._fixed = [self.model.body(i).id for i in range(self.model.nbody)
                       if self.model.body(i).name.startswith("p1")]
        self._f = self.model.sensor("finger_force").adr[0]
        self._enc = [self.model.sensor(n).adr[0] for n in ("enc_x", "enc_y", "enc_z", "enc_yaw", "enc_pitch")]
        self.tare = np.zeros(3)
        self.trace: dict[str, list] = {"t": [], "z_cmd_mm": [], "fz_n": [], "fu_n": [], "tz_nmm": [],
                                       "z_enc_mm": []}
        self._tq = self.model.sensor("finger_torque").adr[0]
        # The joint encoders at each trace entry, for pictures of the attempt (simulator_truth's p2_path).
        self.path: list[tuple] = []

    def place(self, x_mm: float, y_mm: float, z_mm: float, yaw: float, pitch: float = 0.0) -> None:
        """Raw positioning: put P2 (the gripper) at a pose before the fine motion starts.  A positive
        ``pitch`` (radians) lowers P2's edge nearest P1."""
        q = [x_mm * 1e-3, y_mm * 1e-3, z_mm * 1e-3, yaw, pitch]
        for name, v in zip(("x", "y", "z", "yaw", "pitch"), q):
            self.data.qpos[self.model.joint(name).qposadr[0]] = v
        self.data.ctrl[:] = q
        mujoco.mj_forward(self.model, self.data)

    def step(self) -> None:
        self.data.xfrc_applied[self._fixed, 2] = -self.scene.magnet_n   # magnets holding the fixed pieces (III-A)
        mujoco.mj_step(self.model, self.data)
        if not np.isfinite(self.data.qpos).all() or np.abs(self.data.qvel).max() > 1e3 or self._reset_by_mujoco():
            raise SimulationUnstable(f"simulation diverged at t = {self.data.time:.4f} s")

    def _reset_by_mujoco(self) -> bool:
        """MuJoCo resets a state gone bad (NaN control, position...) by itself and only counts a warning."""
        w = self.data.warning
        return any(w[int(k)].number > 0 for k in (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
                                                   mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADCTRL))

    def _to_table(self, vec: np.ndarray) -> np.ndarray:
        """A vector read in the gripper's frame, in the table's axes: turned by the yaw and then the pitch
        joint, as the robot knows them from its encoders."""
        yaw, pitch = self.data.sensordata[self._enc[3]], self.data.sensordata[self._enc[4]]
        c, s = np.cos(yaw), np.sin(yaw)
        w = np.array([c * vec[0] - s * vec[1], s * vec[0] + c * vec[1], vec[2]])
        if pitch:
            k = self._pitch_axis   # Rodrigues' rotation about the pitch axis
            w = w * np.cos(pitch) + np.cross(k, w) * np.sin(pitch) + k * (k @ w) * (1 - np.cos(pitch))
        return w

    def _raw_force(self) -> np.ndarray:
        return self._to_table(self.data.sensordata[self._f: self._f + 3])

    def force(self) -> np.ndarray:
        """Finger force (N, table axes, z up), tared, with sensor noise."""
        return self._raw_force() - self.tare + self.rng.normal(0.0, self.move.force_noise_n, 3)

    def torque_z(self) -> float:
        """Finger torque about the vertical (N mm), with sensor noise (the force noise times 1 mm)."""
        tz = self._to_table(self.data.sensordata[self._tq: self._tq + 3] * 1e3)[2]
        return float(tz + self.rng.normal(0.0, self.move.force_noise_n))

    def torque(self) -> np.ndarray:
        """Finger torque (N mm, table axes) about the gripper, with sensor noise (the force noise times 1 mm)."""
        tq = self._to_table(self.data.sensordata[self._tq: self._tq + 3] * 1e3)
        return tq + self.rng.normal(0.0, self.move.force_noise_n, 3)

    def encoders(self) -> np.ndarray:
        """Joint positions: x, y, z in mm, yaw and pitch in radians."""
        e = np.array([self.data.sensordata[a] for a in self._enc])
        e[:3] *= 1e3
        return e

    def command(self) -> np.ndarray:
        c = self.data.ctrl.copy()
        c[:3] *= 1e3
        return c

    def settle(self, seconds: float) -> None:
        for _ in range(int(seconds / self.scene.timestep)):
            self.step()

    def tare_sensor(self) -> None:
        """Zero the force sensor on what it reads now (the piece's weight hanging free)."""
        self.tare = self._raw_force()

    def _log(self, f: np.ndarray, u: np.ndarray | None = None) -> None:
        tr = self.trace
        tr["t"].append(self.data.time)
        tr["z_cmd_mm"].append(self.data.ctrl[2] * 1e3)
        tr["fz_n"].append(float(f[2]))
        tr["fu_n"].append(float(f[:2] @ u) if u is not None else 0.0)
        tr["tz_nmm"].append(self.torque_z())
        tr["z_enc_mm"].append(float(self.data.sensordata[self._enc[2]] * 1e3))
        self.path.append((self.data.time, *self.encoders()))

    def guarded_down(self, z_end_mm: float, speed_mm_s: float, force_n: float) -> float | None:
        """Lower until the vertical finger force changes by ``force_n``: the z encoder there (mm), or None."""
        dz = speed_mm_s * 1e-3 * self.scene.timestep
        while self.data.ctrl[2] > z_end_mm * 1e-3:
            self.data.ctrl[2] -= dz
            self.step()
            f = self.force()
            self._log(f)
            if abs(f[2]) > force_n:
                return float(self.encoders()[2])
        return None

    def slide(self, direction: np.ndarray, distance_mm: float, speed_mm_s: float, stop,
              press_mm: float | None = None) -> bool:
        """Move the gripper along ``direction`` (unit, plane) until ``stop(force, encoders)`` or the distance.

        With ``press_mm`` the z set point follows the z encoder that far below it: force control that keeps
        a light press on whatever is underneath, and lets the piece go down when it loses contact.
        """
        d = np.asarray(direction, float) * speed_mm_s * 1e-3 * self.scene.timestep
        n = int(distance_mm / (speed_mm_s * self.scene.timestep))
        for _ in range(max(1, n)):
            self.data.ctrl[:2] += d
            if press_mm is not None:
                self.data.ctrl[2] = self.data.sensordata[self._enc[2]] - press_mm * 1e-3
            self.step()
            f = self.force()
            self._log(f, direction)
            if stop(f, self.encoders()):
                return True
        return False

    def finish_trace(self) -> dict:
        return {k: np.array(v) for k, v in self.trace.items()}


def _verdict_from_height(h_mm: float | None, t_mm: float, move: GuardedMoveConfig) -> Verdict:
    if h_mm is None:
        return Verdict.UNDECIDABLE
    h = h_mm / t_mm
    if h < move.seated_fraction:
        return Verdict.CORRECT
    if h > move.blocked_fraction:
        return Verdict.INCORRECT
    return Verdict.UNDECIDABLE


def _start(fixed_mm, moving_mm, error, scene, move, seed) -> PairSim:
    """Raw positioning over the proposed pose with the robot's error, then tare the sensor."""
    sim = PairSim(fixed_mm, moving_mm, scene, move, seed)
    sim.place(error[0], error[1], scene.thickness_mm + move.start_gap_mm, np.deg2rad(error[2]))
    sim.settle(move.settle_s)
    sim.tare_sensor()
    return sim


def attempt_mating(fixed_mm: np.ndarray, moving_mm: np.ndarray, error: tuple[float, float, float] = (0.0, 0.0, 0.0),
                   scene: SceneConfig = SceneConfig(), move: GuardedMoveConfig = GuardedMoveConfig(),
                   seed: int = 0) -> Attempt:
    """Bring P2 (``moving_mm``, placed as proposed) down onto the table beside P1 (``fixed_mm``).

    Parameters
    ----------
    fixed_mm, moving_mm : ndarray (n, 2)
        Outlines in mm, both in P1's frame: ``moving_mm`` where the proposed
        pose puts P2.  ``fixed_mm`` may be a list of outlines (pieces already
        on the table); the first is P1, whose centre of gravity G1 sets the
        direction P1G1.
    error : (dx_mm, dy_mm, dyaw_deg)
        Positioning error of the robot on top of the proposed pose (about P2's
        centre of gravity, where the gripper holds it).
    seed : int
        Seed of the sensor noise; the same seed gives the same trace.

    Returns
    -------
    Attempt
    """
    sim = _start(fixed_mm, moving_mm, error, scene, move, seed)
    # Command a little below the table: the compliant servo presses and the contact shows.
    h = sim.guarded_down(-0.5, move.speed_mm_s, move.contact_force_n)
    verdict = _verdict_from_height(h, scene.thickness_mm, move)
    if verdict == Verdict.CORRECT and not _interlocked(sim, _away_from(fixed_mm, moving_mm), TransitionConfig()):
        verdict = Verdict.INCORRECT   # down on the table but not held by P1: it is not mated with it
    e = sim.encoders()
    return Attempt(verdict, h, sim.finish_trace(), simulator_truth(sim),
                   placed=(float(e[0]), float(e[1]), float(e[3])))


def _away_from(fixed_mm: Any, moving_mm: np.ndarray) -> np.ndarray:
    """Unit vector along P1G1, from P1's centre of gravity towards P2's, from the proposed pose."""
    from shapely.geometry import Polygon

    if np.asarray(fixed_mm[0]).ndim == 2:   # several fixed pieces: P1 is the first
        fixed_mm = fixed_mm[0]
    g1 = np.asarray(Polygon(fixed_mm).centroid.coords[0])
    g2 = np.asarray(Polygon(moving_mm).centroid.coords[0])
    return (g2 - g1) / max(float(np.linalg.norm(g2 - g1)), 1e-12)


def _interlocked(sim: PairSim, u: np.ndarray, trans: TransitionConfig) -> bool:
    """Pull P2, down on the table, away from P1: a mated piece resists (the tab held by the blank's neck)."""
    # No press while pulling: friction on the table under a press would feel like a held tab.
    sim.data.ctrl[2] = sim.data.sensordata[sim._enc[2]]
    sim.settle(0.02)
    sim.tare_sensor()
    return sim.slide(u, trans.pull_mm, trans.speed_mm_s, lambda f, e: abs(f[:2] @ u) > trans.interlock_force_n,
                     press_mm=0.0)


def search_mating(fixed_mm: np.ndarray, moving_mm: np.ndarray, error: tuple[float, float, float] = (0.0, 0.0, 0.0),
                  scene: SceneConfig = SceneConfig(), move: GuardedMoveConfig = GuardedMoveConfig(),
                  trans: TransitionConfig = TransitionConfig(), seed: int = 0) -> Attempt:
    """The guarded move, then transition moves that remove the translation error when it is blocked.

    Same parameters as :func:`attempt_mating`.  The direction P1G1 comes from
    the proposed pose (P1's centroid to P2's), as the robot's plan knows it.
    """
    sim, u, v, _, verdict, h, slides, _ = _guarded_then_transition(fixed_mm, moving_mm, error, scene, move, trans,
                                                                   seed)
    return _finish(sim, verdict, h, u, v, trans, slides)


def _finish(sim: PairSim, verdict: Verdict, h: float | None, u: np.ndarray, v: np.ndarray, trans: TransitionConfig,
            slides: int, turned_deg: float = 0.0) -> Attempt:
    """The attempt's record; a mated P2 is first centred in its free play (:func:`centre_between_edges`), and
    judged incorrect after all when some way it is pushed meets no wall of P1 (it lies beside P1, held only
    by friction when it was pulled)."""
    edges = centre_between_edges(sim, u, v, trans) if verdict == Verdict.CORRECT and trans.centre else ()
    if any(e is None for pair in edges for e in pair):
        verdict = Verdict.INCORRECT   # a mated tab meets a wall of P1 every way it is pushed: this one is not held
    e = sim.encoders()
    return Attempt(verdict, h, sim.finish_trace(), simulator_truth(sim), slides, turned_deg, edges,
                   (float(e[0]), float(e[1]), float(e[3])))


def centre_between_edges(sim: PairSim, u: np.ndarray, v: np.ndarray, trans: TransitionConfig) -> tuple:
    """Transition moves that remove what is left of the translation error once P2 is in (III-B).

    Along P1G1 (``u``) P2 is slid one way until a wall of P1 stops it (edge 1),
    then the other way (edge 2), and left midway; the same across P1G1 (``v``)
    for edges 3 and 4.  A wall shows as a force against the motion above
    ``trans.centre_force_n``; the positions are the x, y encoders.  P2 is held
    a little above the table meanwhile (``trans.centre_lift_mm`` above its
    encoder), so that only the walls resist, then set down.

    Returns ((e1, e2), (e3, e4)): the edges (mm, along u and along v; None
    where no wall was met within ``trans.centre_search_mm``, and then P2 is
    left where it was along that direction).
    """
    sim.data.ctrl[2] = sim.data.sensordata[sim._enc[2]] + trans.centre_lift_mm * 1e-3
    sim.settle(0.05)
    out = []
    for w in (u, v):
        home = sim.encoders()[:2]
        edges = []
        for s in (1.0, -1.0):
            sim.data.ctrl[:2] = home * 1e-3
            sim.settle(0.03)
            sim.tare_sensor()
            hit = sim.slide(s * w, trans.centre_search_mm, trans.centre_speed_mm_s,
                            lambda f, e, d=s * w: f[:2] @ d > trans.centre_force_n)
            edges.append(float(sim.encoders()[:2] @ w) if hit else None)
        if None in edges:
            target = home
        else:
            target = home + (0.5 * (edges[0] + edges[1]) - home @ w) * w
        sim.data.ctrl[:2] = target * 1e-3
        sim.settle(0.05)
        out.append(tuple(edges))
    # Set P2 down on the table again.
    sim.data.ctrl[2] = sim.data.sensordata[sim._enc[2]] - trans.centre_lift_mm * 1e-3
    sim.settle(0.05)
    return tuple(out)


def _guarded_then_transition(fixed_mm, moving_mm, error, scene: SceneConfig, move: GuardedMoveConfig,
                             trans: TransitionConfig, seed: int):
    """The guarded move and, when it is blocked, the transition moves (:func:`search_mating`).

    Returns (sim, u, v, start, verdict, h, slides, blocked): u along P1G1 and v across it, ``start`` where
    the robot put P2 (proposed pose plus its error, mm), and ``blocked`` when the guarded move met P1's top.
    """
    sim = _start(fixed_mm, moving_mm, error, scene, move, seed)
    u = _away_from(fixed_mm, moving_mm)
    v = np.array([-u[1], u[0]])
    h = sim.guarded_down(-0.5, move.speed_mm_s, move.contact_force_n)
    verdict = _verdict_from_height(h, scene.thickness_mm, move)
    start = sim.command()[:2]
    if verdict == Verdict.CORRECT:
        if not _interlocked(sim, u, trans):
            verdict = Verdict.INCORRECT   # down on the table but not held by P1: not mated with it
        return sim, u, v, start, verdict, h, 0, False
    if verdict == Verdict.UNDECIDABLE:
        return sim, u, v, start, verdict, h, 0, False
    verdict, h, slides = _transition_moves(sim, start, u, v, move, trans, h)
    return sim, u, v, start, verdict, h, slides, True


def _transition_moves(sim: PairSim, start: np.ndarray, u: np.ndarray, v: np.ndarray, move: GuardedMoveConfig,
                      trans: TransitionConfig, h: float | None) -> tuple[Verdict, float | None, int]:
    """Slides along P1G1 from ``start`` (mm) at lateral offsets until P2 drops and interlocks.

    Returns the verdict, the contact height (``h``, the blocked one, when none interlocks) and the slides.
    """
    t = sim.t_mm
    k_max = int(round(trans.lateral_range_mm / trans.lateral_step_mm))
    offsets = [0.0] + [s * k * trans.lateral_step_mm for k in range(1, k_max + 1) for s in (1, -1)]
    slides = 0
    tilt = np.deg2rad(trans.tilt_deg)
    for off in offsets:
        # Lift clear, go back towards P1 (so P2 overlaps it), tilt, press lightly on its top.
        sim.data.ctrl[2] = (t + 0.5 + (sim.reach_mm * np.sin(tilt) if tilt else 0.0)) * 1e-3
        sim.settle(0.02)
        xy = start - trans.back_mm * u + off * v
        sim.data.ctrl[:2] = xy * 1e-3
        if tilt:
            sim.data.ctrl[4] = tilt
        sim.settle(0.03)
        sim.tare_sensor()
        hc = sim.guarded_down(-0.5, move.speed_mm_s, move.contact_force_n)
        if hc is None:
            continue
        if hc / t < move.seated_fraction:        # it went straight down at this offset: held by P1?
            _tilt_back(sim, trans)
            if _interlocked(sim, u, trans):
                return Verdict.CORRECT, hc, slides
            continue
        sim.data.ctrl[2] = (hc - trans.press_mm) * 1e-3
        sim.settle(0.02)
        slides += 1
        # Contact with P1's top is lost when the gripper drops most of the thickness below the contact
        # (level, that is the seated fraction of the thickness above the table).
        drop_to = hc - (1.0 - move.seated_fraction) * t if tilt else move.seated_fraction * t
        dropped = sim.slide(u, trans.back_mm + trans.slide_mm, trans.speed_mm_s,
                            lambda f, e, drop_to=drop_to: e[2] < drop_to,     # contact with P1's top lost
                            press_mm=trans.press_mm)
        if not dropped:
            continue
        _tilt_back(sim, trans)
        # Down onto the table under the light press; only a piece that reaches it is tested for interlock.
        sim.data.ctrl[2] = -trans.press_mm * 1e-3
        sim.settle(0.04)
        if sim.encoders()[2] > trans.home_fraction * t:
            continue
        if _interlocked(sim, u, trans):
            return Verdict.CORRECT, float(sim.encoders()[2]), slides
    return Verdict.INCORRECT, h, slides


def _tilt_back(sim: PairSim, trans: TransitionConfig) -> None:
    """Bring the pitch back to level, pressing lightly so that P2 keeps contact as it turns down."""
    start = sim.data.ctrl[4]
    if not start:
        return
    n = max(1, int(trans.tilt_back_s / sim.scene.timestep))
    for k in range(1, n + 1):
        sim.data.ctrl[4] = start * (1 - k / n)
        sim.data.ctrl[2] = sim.data.sensordata[sim._enc[2]] - trans.press_mm * 1e-3
        sim.step()
        sim._log(sim.force())


def fine_mating(fixed_mm: np.ndarray, moving_mm: np.ndarray, error: tuple[float, float, float] = (0.0, 0.0, 0.0),
                scene: SceneConfig = SceneConfig(), move: GuardedMoveConfig = GuardedMoveConfig(),
                trans: TransitionConfig = TransitionConfig(), fine: FineAssemblyConfig = FineAssemblyConfig(),
                seed: int = 0) -> Attempt:
    """:func:`search_mating`, and when its transition moves fail, fine assembly that corrects the rotation
    from elbow hits (III-B), then the transition moves again.

    A P2 turned by more than the clearance allows rests, pressed down over its proposed pose, on P1's top
    with one elbow (the end of its mating side that the turn brings towards P1): the vertical contact
    force, off to that side, gives a torque about P1G1 whose sign tells a left from a right elbow hit,
    so the way to turn back (measured on the generator's 25 mm pair, turned 3 to 6 degrees with up to
    0.3 mm shift: the sign was right in 32 of 32 landings, 0.55 to 2.2 N mm against 0.005 N mm of noise).
    The robot turns P2 by ``fine.turn_step_deg`` against the hit and lands again, until the torque falls
    below ``fine.elbow_torque_nmm`` (no elbow on P1) or it has turned ``fine.max_turn_deg``.
    """
    sim, u, v, start, verdict, h2, slides, blocked = _guarded_then_transition(fixed_mm, moving_mm, error, scene,
                                                                              move, trans, seed)
    if not blocked or verdict == Verdict.CORRECT:
        return _finish(sim, verdict, h2, u, v, trans, slides)
    t = scene.thickness_mm
    turned = 0.0
    last_sign = 0.0
    while abs(turned) + fine.turn_step_deg <= fine.max_turn_deg + 1e-9:
        # Land over the proposed pose and feel which elbow rests on P1.
        sim.data.ctrl[2] = (t + 0.5) * 1e-3
        sim.settle(0.02)
        sim.data.ctrl[:2] = start * 1e-3
        sim.settle(fine.settle_s)
        sim.tare_sensor()
        hc = sim.guarded_down(-0.5, move.speed_mm_s, move.contact_force_n)
        if hc is None or hc / t < move.seated_fraction:
            break   # nothing to rest on: let the transition moves take it from here
        sim.data.ctrl[2] = (hc - fine.press_mm) * 1e-3
        sim.settle(fine.settle_s)
        tu = float(sim.torque()[:2] @ u)
        if abs(tu) < fine.elbow_torque_nmm:
            break
        sign = 1.0 if tu > 0 else -1.0   # an elbow on the +v side (torque < 0) means P2 is turned too far CCW
        if last_sign and sign != last_sign:
            break   # the hit changed sides: turned past the fit
        last_sign = sign
        sim.data.ctrl[2] = (t + 0.5) * 1e-3
        sim.settle(0.02)
        sim.data.ctrl[3] += np.deg2rad(sign * fine.turn_step_deg)
        turned += sign * fine.turn_step_deg
        sim.settle(fine.settle_s)
    if turned:
        verdict, h2, more = _transition_moves(sim, start, u, v, move, trans, h2)
        slides += more
    return _finish(sim, verdict, h2, u, v, trans, slides, turned)
