"""Self-checks of a generated set: does the truth describe the images?

Used by the tests and by ``benchmarks/generate.py``.  The check finds each
piece in the rendered sheet on its own (a sub-pixel iso-contour halfway
between background and card colour), maps it through the truth transform
and measures how far it lies from the true cut outline.
"""

from __future__ import annotations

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
