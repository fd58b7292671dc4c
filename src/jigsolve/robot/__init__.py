"""The robot stage (Burdea & Wolfson, III and appendix): force-guided mating in MuJoCo.

scene.py builds the MuJoCo scene from outlines; controllers.py holds the moves
(guarded move, transition moves) and the verdict; experiments.py the rotation
sweep and the four-piece block; uncertainty.py the appendix's error model;
assembly.py assembles a solution piece by piece; render.py and plot.py draw.
"""

import os

# Offscreen rendering without a display: EGL, unless the user chose another backend.  Must be set
# before MuJoCo is first imported.
os.environ.setdefault("MUJOCO_GL", "egl")
