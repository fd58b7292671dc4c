"""The simulated assembly watched: each mating rendered frame by frame by MuJoCo's offscreen renderer (EGL), the
force on the finger plotted beside it, written as an MP4 or a GIF.

The pictures replay what :func:`jigsolve.robot.assembly.assemble_in_simulation` simulated: each piece is
carried in from above, then follows the path the two-piece simulation gave it (III), and keeps the colour of
its verdict.  The camera looks down at a slant so that a piece left standing on its neighbour shows.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import shapely

from ..config import check_numbers
from .render import RGBA
from .scene import SceneConfig, piece_parts_m, prism_mesh_assets

__all__ = ["VideoConfig", "world_xml", "frame_schedule", "force_panel", "render_video"]

MOVING = (0.25, 0.55, 0.95, 1.0)   # the piece in the gripper, before its verdict
HIDDEN_Z = -0.5                    # m: pieces not yet brought in wait under the table


@dataclass(frozen=True)
class VideoConfig:
    """The video's size and pace.

    Parameters
    ----------
    width, height : int
        The rendered scene, px; the force plot is added on the right.
    plot_width : int
        The force plot's width, px.
    fps : int
        Frames per second.
    speed : float
        Simulated seconds per second of video (1: real time).
    carry_frames, hold_frames : int
        Frames bringing each piece down from above, and frames showing its verdict.
    carry_mm : float
        Height the pieces are brought in from, mm.
    tilt_deg : float
        The camera's slant from looking straight down, degrees.
    """

    width: int = 720
    height: int = 480
    plot_width: int = 400
    fps: int = 25
    speed: float = 1.0
    carry_frames: int = 8
    hold_frames: int = 5
    carry_mm: float = 30.0
    tilt_deg: float = 35.0

    def __post_init__(self) -> None:
        check_numbers(self, positive=("width", "height", "plot_width", "fps", "speed", "carry_mm"))
        if not (0 <= self.tilt_deg < 80 and self.carry_frames >= 1 and self.hold_frames >= 0):
            raise ValueError("tilt_deg must be 0-80, carry_frames at least 1 and hold_frames at least 0")


def _mirror(q) -> np.ndarray:
    """A quaternion (w, x, y, z) seen in the world mirrored across y (the scans' y runs down, the world's up)."""
    return np.array([q[0], -q[1], q[2], -q[3]], float)


def world_xml(outlines_mm: dict[int, np.ndarray], scene: SceneConfig = SceneConfig(),
              vcfg: VideoConfig = VideoConfig()) -> tuple[str, dict[int, np.ndarray]]:
    """MJCF of every piece as a mocap body centred on its centroid, a table and a slanted camera.

    Parameters
    ----------
    outlines_mm : dict of int to ndarray (n, 2)
        Each piece's outline in the assembled puzzle, mm, y down as on the scans.
    scene : SceneConfig
    vcfg : VideoConfig

    Returns
    -------
    xml : str
    centres : dict of int to ndarray (2,)
        Each piece's centroid, mm, in the outlines' frame.
    """
    t = scene.thickness_mm * 1e-3
    centres = {pid: np.asarray(shapely.Polygon(o).centroid.coords[0]) for pid, o in outlines_mm.items()}
    assets, bodies = [], []
    for pid, outline in outlines_mm.items():
        local = (np.asarray(outline, float) - centres[pid]) * (1, -1)
        a, names = prism_mesh_assets(f"q{pid}", piece_parts_m(local, scene, f"piece {pid}", scene.clearance_mm / 2), t)
        assets.append(a)
        geoms = "".join(f'<geom type="mesh" mesh="{n}" rgba="0.7 0.7 0.7 1"/>' for n in names)
        bodies.append(f'<body name="q{pid}" mocap="true" pos="0 0 {HIDDEN_Z}">{geoms}</body>')
    pts = np.vstack(list(outlines_mm.values())) * (1, -1) * 1e-3
    centre, span = 0.5 * (pts.min(axis=0) + pts.max(axis=0)), float(np.ptp(pts, axis=0).max()) * 1.15
    fovy, tilt = 30.0, np.radians(vcfg.tilt_deg)
    dist = span / 2 / np.tan(np.radians(fovy / 2))
    cam = (centre[0], centre[1] - np.sin(tilt) * dist, np.cos(tilt) * dist)
    xml = f"""<mujoco model="jigsolve assembly video">
  <visual><global offwidth="{vcfg.width}" offheight="{vcfg.height}"/><quality shadowsize="0" offsamples="2"/></visual>
  <asset>{"".join(assets)}</asset>
  <worldbody>
    <light pos="{centre[0]} {centre[1] - dist} {dist * 2}" dir="0 0.4 -1" diffuse="0.8 0.8 0.8" castshadow="false"/>
    <geom type="plane" pos="{centre[0]} {centre[1]} 0" size="{span} {span} 0.01" rgba="0.93 0.93 0.9 1"/>
    {"".join(bodies)}
    <camera name="view" pos="{cam[0]} {cam[1]} {cam[2]}" xyaxes="1 0 0 0 {np.cos(tilt)} {np.sin(tilt)}"
            fovy="{fovy}"/>
  </worldbody>
</mujoco>"""
    return xml, centres


def _yaw_quat(yaw: float) -> np.ndarray:
    return np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])


def frame_schedule(results: list, vcfg: VideoConfig = VideoConfig()) -> list[tuple[int, float | None]]:
    """Which mating each frame shows and at what simulated time.

    Parameters
    ----------
    results : list of MatingResult
        With their ``path`` recorded (``assemble_in_simulation(..., record=True)``).
    vcfg : VideoConfig

    Returns
    -------
    list of (int, float or None)
        (index into ``results``, time into its simulation in s): from -1.0 up to 0 while it is carried in
        (the fraction of the way still to go, negated), None while its verdict is held.
    """
    frames: list[tuple[int, float | None]] = []
    for k, r in enumerate(results):
        frames += [(k, -(1.0 - i / vcfg.carry_frames)) for i in range(vcfg.carry_frames)]
        if r.path is not None and len(r.path):
            t0, t1 = float(r.path[0, 0]), float(r.path[-1, 0])
            n = max(1, int(np.ceil((t1 - t0) / vcfg.speed * vcfg.fps)))
            frames += [(k, t0 + (t1 - t0) * i / n) for i in range(n + 1)]
        frames += [(k, None)] * vcfg.hold_frames
    return frames


def _pose(r, when: float | None, centre: np.ndarray, vcfg: VideoConfig) -> tuple[np.ndarray, np.ndarray]:
    """Position (m, world) and quaternion of the piece of mating ``r`` at ``when`` (see :func:`frame_schedule`)."""
    path = r.path
    have = path is not None and len(path)
    if when is None or (when >= 0 and not have):
        dx, dy, dyaw = r.motion
        return np.array([centre[0] + dx, -(centre[1] + dy), 0.0]) * 1e-3, _mirror(_yaw_quat(dyaw))
    if when >= 0:
        row = np.array([np.interp(when, path[:, 0], path[:, j]) for j in range(8)])
        quat = row[4:8] / np.linalg.norm(row[4:8])
        return np.array([centre[0] + row[1], -(centre[1] + row[2]), row[3]]) * 1e-3, _mirror(quat)
    start = path[0] if have else np.array([0, 0, 0, 0, 1, 0, 0, 0], float)
    z = start[3] + (vcfg.carry_mm - start[3]) * -when
    return np.array([centre[0] + start[1], -(centre[1] + start[2]), z]) * 1e-3, _mirror(start[4:8])


def force_panel(r, when: float | None, vcfg: VideoConfig) -> np.ndarray:
    """The finger's vertical force over the mating so far (RGB, ``plot_width`` x ``height``), with its text.

    Parameters
    ----------
    r : MatingResult
        With ``force`` recorded: (n, 2) of t (s) and the vertical force (N).
    when : float or None
        The simulated time shown (None: the whole mating, with its verdict).
    vcfg : VideoConfig

    Returns
    -------
    ndarray (height, plot_width, 3) uint8
    """
    W, H = vcfg.plot_width, vcfg.height
    img = np.full((H, W, 3), 255, np.uint8)
    put = lambda text, y, size=0.55, colour=(0, 0, 0), x=12: cv2.putText(img, text, (x, y), cv2.FONT_HERSHEY_SIMPLEX,
                                                                          size, colour, 1, cv2.LINE_AA)
    put(f"piece {r.piece} to row {r.row}, column {r.col}", 28, 0.6)
    put(f"mated with piece {r.neighbour}" if r.neighbour is not None else "laid first, no neighbour", 52)
    x0, x1, y0, y1 = 50, W - 15, 90, H - 70
    cv2.rectangle(img, (x0, y0), (x1, y1), (180, 180, 180), 1)
    put("finger force, vertical (N)", y0 - 8, 0.45, (80, 80, 80))
    put("time (s)", y1 + 22, 0.45, (80, 80, 80), (x0 + x1) // 2 - 30)
    force = r.force
    if force is not None and len(force) > 1:
        t, f = force[:, 0], force[:, 1]
        lo, hi = min(float(f.min()), -0.5), max(float(f.max()), 0.5)
        X = lambda v: (x0 + (v - t[0]) / max(t[-1] - t[0], 1e-9) * (x1 - x0)).astype(np.int32)
        Y = lambda v: (y1 - (v - lo) / (hi - lo) * (y1 - y0)).astype(np.int32)
        zero = int(Y(np.array(0.0)))
        cv2.line(img, (x0, zero), (x1, zero), (210, 210, 210), 1)
        put(f"{hi:.1f}", y0 + 12, 0.4, (80, 80, 80)), put(f"{lo:.1f}", y1 - 2, 0.4, (80, 80, 80))
        upto = len(t) if when is None else int(np.searchsorted(t, when)) + 1 if when >= 0 else 0
        if upto > 1:
            pts = np.stack([X(t[:upto]), Y(f[:upto])], axis=1)
            cv2.polylines(img, [pts], False, (30, 90, 200), 2, cv2.LINE_AA)
        put(f"{t[-1] - t[0]:.2f}", y1 + 22, 0.4, (80, 80, 80), x1 - 30)
    if when is None:
        v = r.verdict.value if r.verdict is not None else (r.note or "no mating")
        rgb = tuple(int(255 * c) for c in RGBA[r.verdict.value if r.verdict is not None else None][:3])
        put(f"verdict: {v}", H - 22, 0.65, rgb)
    return img


class _Writer:
    """Frames into an MP4 (OpenCV's MPEG-4 part 2 encoder: the H.264 one needs a hardware device) or a GIF
    (Pillow), written under a temporary name and moved into place when whole."""

    def __init__(self, path: Path, fps: int, size: tuple[int, int]):
        self.path, self.fps, self.size = Path(path), fps, size
        self.part = self.path.with_name(f".{self.path.stem}.part{self.path.suffix}")
        self.gif = self.path.suffix.lower() == ".gif"
        self.frames: list = []
        self.codec = "gif" if self.gif else "mp4v"
        if not self.gif:
            self.video = cv2.VideoWriter(str(self.part), cv2.VideoWriter.fourcc(*self.codec), fps, size)
            if not self.video.isOpened():
                raise OSError(f"{path}: OpenCV cannot write MP4 here; name a .gif instead")

    def add(self, rgb: np.ndarray) -> None:
        if self.gif:
            from PIL import Image

            self.frames.append(Image.fromarray(rgb).quantize(colors=128, method=Image.Quantize.MEDIANCUT))
        else:
            self.video.write(np.ascontiguousarray(rgb[..., ::-1]))

    def close(self) -> None:
        if self.gif:
            self.frames[0].save(self.part, save_all=True, append_images=self.frames[1:], duration=1000 // self.fps,
                                loop=0, optimize=True)
        else:
            self.video.release()
        os.replace(self.part, self.path)

    def discard(self) -> None:
        if not self.gif:
            self.video.release()
        self.part.unlink(missing_ok=True)


def render_video(results: list, outlines_mm: dict[int, np.ndarray], path: str | Path,
                 scene: SceneConfig = SceneConfig(), vcfg: VideoConfig = VideoConfig(), progress=None) -> dict:
    """Render the assembly frame by frame and write it to ``path`` (.mp4 or .gif).

    Parameters
    ----------
    results : list of MatingResult
        In assembly order, with ``path`` and ``force`` recorded (``assemble_in_simulation(..., record=True)``).
    outlines_mm : dict of int to ndarray
        Each piece's outline in the assembled puzzle, mm (as ``assemble_in_simulation`` returns them).
    path : str or Path
        The file to write; nothing is left there when rendering fails.
    scene : SceneConfig
    vcfg : VideoConfig
    progress : callable, optional
        ``progress(done, total)`` after each frame.

    Returns
    -------
    dict
        ``frames``, ``seconds`` of video, ``codec``, ``bytes`` written.

    Raises
    ------
    RuntimeError
        The machine has no usable OpenGL for MuJoCo's renderer (set ``MUJOCO_GL=egl`` or ``osmesa``).
    """
    import mujoco

    used = {r.piece: outlines_mm[r.piece] for r in results}
    xml, centres = world_xml(used, scene, vcfg)
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mocap = {pid: model.body_mocapid[model.body(f"q{pid}").id] for pid in used}
    geoms = {pid: [g for g in range(model.ngeom) if model.geom_bodyid[g] == model.body(f"q{pid}").id] for pid in used}
    schedule = frame_schedule(results, vcfg)
    try:
        renderer = mujoco.Renderer(model, vcfg.height, vcfg.width)
    except Exception as e:   # no GL context
        raise RuntimeError(f"MuJoCo cannot render here ({e}); set MUJOCO_GL=egl (or osmesa)") from None
    writer = _Writer(Path(path), vcfg.fps, (vcfg.width + vcfg.plot_width, vcfg.height))
    try:
        with renderer:
            for n, (k, when) in enumerate(schedule):
                _pose_world(model, data, results, k, when, centres, mocap, geoms, vcfg)
                mujoco.mj_forward(model, data)
                renderer.update_scene(data, camera="view")
                writer.add(np.hstack([renderer.render(), force_panel(results[k], when, vcfg)]))
                if progress:
                    progress(n + 1, len(schedule))
        writer.close()
    except BaseException:
        writer.discard()
        raise
    return {"frames": len(schedule), "seconds": round(len(schedule) / vcfg.fps, 2), "codec": writer.codec,
            "bytes": Path(path).stat().st_size}


def _pose_world(model, data, results: list, k: int, when, centres: dict, mocap: dict, geoms: dict,
                vcfg: VideoConfig) -> None:
    """Every piece where frame (k, when) shows it: those mated before k at rest in their verdict's colour, k's
    piece on its way, the rest hidden under the table."""
    for j, r in enumerate(results):
        m = mocap[r.piece]
        if j > k:
            data.mocap_pos[m] = (0.0, 0.0, HIDDEN_Z)
            continue
        pos, quat = _pose(r, None if j < k else when, centres[r.piece], vcfg)
        data.mocap_pos[m], data.mocap_quat[m] = pos, quat
        done = j < k or when is None
        verdict = r.verdict.value if r.verdict is not None else None
        model.geom_rgba[geoms[r.piece]] = RGBA.get(verdict, RGBA[None]) if done else MOVING
