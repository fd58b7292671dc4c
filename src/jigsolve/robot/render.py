"""Pictures of the simulated assembly: MuJoCo's offscreen renderer, or a top-down drawing where it is missing."""

from __future__ import annotations

import numpy as np

from .scene import SceneConfig, prism_mesh_assets, piece_parts_m

# RGBA per verdict for the rendering (the drawing uses the same hues)
RGBA = {"correct": (0.31, 0.67, 0.24, 1), "incorrect": (0.82, 0.16, 0.16, 1), "undecidable": (0.86, 0.67, 0.16, 1),
        None: (0.67, 0.67, 0.67, 1)}


def final_state_xml(outlines_mm: dict[int, np.ndarray], colour: dict[int, str | None],
                    cfg: SceneConfig = SceneConfig(), width: int = 1200, height: int = 900) -> str:
    """MJCF of every piece lying where the simulation left it (static bodies) and a camera looking down."""
    t = cfg.thickness_mm * 1e-3
    pts = np.vstack(list(outlines_mm.values()))
    centre = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    assets, bodies = [], []
    for pid, outline in outlines_mm.items():
        parts = piece_parts_m(np.asarray(outline) - centre, cfg, f"piece {pid}", cfg.clearance_mm / 2)
        a, names = prism_mesh_assets(f"q{pid}", parts, t)
        assets.append(a)
        rgba = " ".join(f"{c:g}" for c in RGBA.get(colour.get(pid), RGBA[None]))
        bodies.append(f'<body name="q{pid}">' + "".join(f'<geom type="mesh" mesh="{n}" rgba="{rgba}"/>' for n in names)
                      + "</body>")
    span = float(np.ptp(pts, axis=0).max()) * 1e-3 * 1.08
    fovy = 30.0
    dist = span / 2 / np.tan(np.radians(fovy / 2))   # the vertical field of view, the narrower one, fits it
    return f"""<mujoco model="jigsolve assembly">
  <visual><global offwidth="{width}" offheight="{height}"/><quality shadowsize="4096"/></visual>
  <asset>{"".join(assets)}</asset>
  <worldbody>
    <light pos="0 0 {dist * 2}" dir="0 0 -1" diffuse="0.8 0.8 0.8"/>
    <geom type="plane" size="{span} {span} 0.01" rgba="0.95 0.95 0.95 1"/>
    {"".join(bodies)}
    <camera name="top" pos="0 0 {dist}" xyaxes="1 0 0 0 1 0" fovy="{fovy}"/>
  </worldbody>
</mujoco>"""


def render_final_state(outlines_mm: dict[int, np.ndarray], colour: dict[int, str | None],
                       cfg: SceneConfig = SceneConfig(), width: int = 1200, height: int = 900) -> np.ndarray | None:
    """An RGB image from MuJoCo's offscreen renderer looking down on the assembled pieces, or None when
    the machine has no usable OpenGL (the caller then draws instead)."""
    import mujoco

    try:
        model = mujoco.MjModel.from_xml_string(final_state_xml(outlines_mm, colour, cfg, width, height))
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        with mujoco.Renderer(model, height, width) as r:
            r.update_scene(data, camera="top")
            # Looking down, the world's y runs up the picture; the scans' y runs down: flip to match them.
            return r.render()[::-1].copy()
    except Exception:  # no GL context (no EGL/OSMesa): fall back to the drawing
        return None
