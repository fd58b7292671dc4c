"""The robot stage (Burdea & Wolfson, III and appendix): force-guided mating in MuJoCo.

scene.py builds the MuJoCo scene from outlines; controllers.py holds the moves
(guarded move, transition moves) and the verdict; experiments.py the rotation
sweep and the four-piece block; uncertainty.py the appendix's error model;
assembly.py assembles a solution piece by piece; render.py and plot.py draw.
"""

import os

# Offscreen rendering without a display: EGL, unless the user chose another backend.  Must be set
# before MuJoCo is first imported.
# A value MuJoCo does not know would stop the physics too (MuJoCo refuses to import): the simulation needs
# no OpenGL, so such a value is replaced by EGL, and a renderer that then fails falls back to the drawing.
GL_BACKENDS = ("egl", "osmesa", "glfw", "glx", "cgl", "wgl", "enable", "enabled", "on", "true", "1",
               "disable", "disabled", "off", "false", "0")
if os.environ.get("MUJOCO_GL", "egl").lower().strip() not in GL_BACKENDS:
    os.environ["MUJOCO_GL"] = "egl"
os.environ.setdefault("MUJOCO_GL", "egl")

from ..extras import require  # noqa: E402 - after MUJOCO_GL is set, before MuJoCo is imported

require("mujoco", "robot", "the robot")
