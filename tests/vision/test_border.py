"""A frame piece whose straight side lies along the image border (a tight crop) is whole; one cut off is not."""

import cv2
import numpy as np
import pytest

from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
from jigsolve.vision import extract_pieces
from jigsolve.vision.pipeline import border_runs


def _tight_crop(tmp_path, cut_in: float, seed: int = 4):
    """A sheet turned so that an edge piece's straight side is level, cropped along that side's line
    (``cut_in`` px into the piece): the image border runs where the puzzle's border was."""
    synth = make_synth(SynthConfig(cut=CutConfig(4, 5), scan=ScanConfig(px=120, per_sheet=20), seed=seed))
    pad = 300
    rgb = cv2.copyMakeBorder(synth.render_sheet(0), pad, pad, pad, pad, cv2.BORDER_CONSTANT, value=(8, 8, 8))
    piece = next(p for p in synth.truth.pieces if p.kind == "edge")
    corners = np.asarray(piece.corners, float) + pad
    k = next(i for i, s in enumerate(piece.sides) if s.kind == "flat")
    a, b = corners[k], corners[(k + 1) % 4]
    turn = cv2.getRotationMatrix2D(tuple(map(float, (a + b) / 2)), float(np.degrees(np.arctan2(*(b - a)[::-1]))), 1)
    level = cv2.warpAffine(rgb, turn, rgb.shape[1::-1], flags=cv2.INTER_LINEAR, borderValue=(8, 8, 8))
    line = (turn @ np.r_[a, 1])[1]
    below = (turn @ np.r_[np.asarray(piece.centroid) + pad, 1])[1] > line
    crop = level[int(round(line + cut_in)):] if below else level[: int(round(line - cut_in)) + 1][::-1]
    path = tmp_path / f"crop_{cut_in:g}.png"
    cv2.imwrite(str(path), np.ascontiguousarray(crop[..., ::-1]))
    return path, (turn @ np.r_[np.asarray(piece.centroid) + pad, 1])[0]


@pytest.mark.parametrize("cut_in, kept", [(0, True), (20, False), (35, False)])
def test_a_straight_side_on_the_border_is_whole_and_a_cut_piece_is_not(tmp_path, cut_in, kept):
    path, x = _tight_crop(tmp_path, cut_in)
    res = extract_pieces([str(path)])
    found = [p for p in res.solution.pieces if abs(p.centroid[0] - x) < 40]
    assert bool(found) == kept
    if kept:
        assert found[0].kind == "edge" and [s.kind for s in found[0].sides].count("flat") == 1
        assert found[0].sides[0].colours is not None       # its picture along the sides read as any other's
    # every other blob on the border is a cut one: rejected as before
    assert all(r["reason"] == "cut off by the image border" for r in res.solution.rejected)
    assert len(res.solution.rejected) >= 2


def test_border_runs_measure_the_contact_with_each_image_side():
    labels = np.zeros((10, 12), int)
    labels[0, 2:7] = 1
    labels[0, 8:10] = 1
    labels[:4, 2:10][1:] = 1
    labels[5:, 11] = 2
    assert border_runs(labels, 1, (0, 4, 2, 10)) == {"top": 5.0}
    assert border_runs(labels, 2, (5, 10, 11, 12)) == {"bottom": 1.0, "right": 5.0}
