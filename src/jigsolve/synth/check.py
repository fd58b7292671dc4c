"""Self-checks of a generated set: does the truth describe the images?

Used by the tests and by ``benchmarks/generate.py``.  The check finds each
piece in the rendered sheet on its own (a sub-pixel iso-contour halfway
between background and card colour), maps it through the truth transform
and measures how far it lies from the true cut outline.
"""

from __future__ import annotations

import cv2
import numpy as np
import shapely
from shapely.geometry import LineString
from skimage import measure

from .generate import SynthSet
from .scan import BACK_CARD, FRONT_CARD, apply_pose, parse_colour


def found_outlines(image: np.ndarray, background: str, back: bool, min_points: int = 100) -> list[np.ndarray]:
    """Closed sub-pixel boundaries (x, y) of plain pieces in a rendered sheet."""
    bg = np.array(parse_colour(background), float)
    card = np.array(BACK_CARD if back else FRONT_CARD, float)
    level = (image.astype(float) - bg) @ (card - bg) / np.dot(card - bg, card - bg)
    return [c[:, ::-1] for c in measure.find_contours(level, 0.5) if len(c) >= min_points]


def outline_errors(synth: SynthSet, sheet_index: int, image: np.ndarray | None = None,
                   transforms: dict[int, np.ndarray] | None = None) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Per piece of a sheet: (distances in px from the found boundary, mapped by the truth transform,
    to the true outline; the found boundary in sheet pixels)."""
    cfg = synth.config.scan
    if image is None:
        image = synth.render_sheet(sheet_index)
    contours = found_outlines(image, cfg.background, cfg.back)
    centroid = {p.id: np.array(p.centroid) for p in synth.truth.pieces}
    if transforms is None:
        transforms = {pl.piece: pl.transform for pz in synth.truth.puzzles for pl in pz.placements}
    out = {}
    for sp in synth.sheets[sheet_index].pieces:
        found = min(contours, key=lambda c: np.linalg.norm(c.mean(axis=0) - centroid[sp.id]))
        ref = synth.outline_px(sp.puzzle, sp.row, sp.col)
        line = LineString(np.vstack([ref, ref[:1]]))
        out[sp.id] = (shapely.distance(shapely.points(apply_pose(transforms[sp.id], found)), line), found)
    return out


def edge_stats(rgb: np.ndarray) -> dict:
    """Edge transition width (px, 20-80 % of the step) and noise (grey levels) of a scan of light pieces on
    a dark background: the same measure for real and simulated scans."""
    g = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY).astype(float)
    t, _ = cv2.threshold(g.astype(np.uint8), 0, 255, cv2.THRESH_OTSU)
    lo, hi = np.median(g[g < t]), np.median(g[g > t])
    d = (g - lo) / (hi - lo)
    m = cv2.morphologyEx((d > 0.5).astype(np.uint8), cv2.MORPH_OPEN, np.ones((5, 5), np.uint8))
    cs, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    per = sum(cv2.arcLength(c, True) for c in cs if cv2.contourArea(c) > 5000)
    k = np.ones((9, 9), np.uint8)
    band = cv2.dilate(m, k) > cv2.erode(m, k)
    far = np.ones((15, 15), np.uint8)
    return {
        "edge_width_px": round(float(((d > 0.2) & (d < 0.8) & band).sum() / per), 3),
        "background_noise": round(float(g[cv2.dilate(m, far) == 0].std()), 2),
        "piece_texture": round(float(g[cv2.erode(m, far) > 0].std()), 2),
    }
