"""The drop shadow of a phone photo (vision.shadow), on drawn images."""

from __future__ import annotations

from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from jigsolve.vision.contour import signed_area
from jigsolve.vision.shadow import (ShadowConfig, scan_shadow, shadow_coloured, shadow_vector, stripped,
                                   without_shadow)

BOARD = np.array([88.0, -12.0, 2.0])   # a pale mint board, CIELAB


def _photo(shadow: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """A board with nine discs and squares of print (dark, white, red), each with its shadow swept along
    ``shadow``: the Lab image and the pieces as segmented (shadow included)."""
    lab = np.tile(BOARD.astype(np.float32), (400, 400, 1))
    truth = np.zeros((400, 400), np.uint8)
    for k in range(9):
        cx, cy = 70 + 130 * (k % 3), 70 + 130 * (k // 3)
        if k % 2:
            cv2.circle(truth, (cx, cy), 45, 1, -1)
        else:
            cv2.rectangle(truth, (cx - 40, cy - 40), (cx + 40, cy + 40), 1, -1)
    swept = truth.copy()
    for t in range(1, 1 + max(abs(shadow[0]), abs(shadow[1]))):
        m = np.float32([[1, 0, shadow[0] * t / max(abs(shadow[0]), abs(shadow[1]))],
                        [0, 1, shadow[1] * t / max(abs(shadow[0]), abs(shadow[1]))]])
        swept |= cv2.warpAffine(truth, m, (400, 400), flags=cv2.INTER_NEAREST)
    band = swept.astype(bool) & ~truth.astype(bool)
    lab[band] = BOARD * np.array([0.5, 0.8, 0.8], np.float32)
    prints = [(20.0, 0.0, 0.0), (97.0, 0.0, 0.0), (50.0, 60.0, 40.0)]
    _, labels = cv2.connectedComponents(truth)
    for k in range(1, labels.max() + 1):
        lab[labels == k] = prints[k % 3]
    return lab, swept.astype(bool)


def test_stripped_takes_the_rim_facing_away_from_the_shift():
    mask = np.zeros((20, 20), bool)
    mask[5:15, 5:15] = True
    rim = stripped(mask, (-3, 0))
    assert rim.sum() == 30 and rim[5:15, 5:8].all()


@pytest.mark.parametrize("shadow", [(-7, 0), (0, 6), (5, 5)])
def test_the_shadow_vector_is_measured(shadow):
    lab, mask = _photo(shadow)
    v = shadow_vector(mask, shadow_coloured(lab, BOARD), ShadowConfig())
    assert np.allclose(v, shadow, atol=1.0)


def test_no_shadow_no_vector():
    lab, mask = _photo((0, 0))
    assert shadow_vector(mask, shadow_coloured(lab, BOARD), ShadowConfig()) == (0.0, 0.0)


def test_a_shadow_within_the_blur_is_left():
    lab, mask = _photo((-2, 0))
    assert shadow_vector(mask, shadow_coloured(lab, BOARD), ShadowConfig()) == (0.0, 0.0)


def test_the_shadow_comes_off_the_outline_in_its_orientation():
    square = np.array([[0, 0], [0, 100], [100, 100], [100, 0]], float)   # one orientation
    swept = np.array([[-8, 0], [-8, 100], [100, 100], [100, 0]], float)   # swept 8 px along -x
    out = without_shadow(swept, (-8.0, 0.0))
    assert abs(abs(signed_area(out)) - abs(signed_area(square))) < 1.0
    assert np.sign(signed_area(out)) == np.sign(signed_area(swept))
    assert out[:, 0].min() == pytest.approx(0.0)
    assert without_shadow(swept, (0.0, 0.0)) is swept


def test_the_config_checks_itself():
    with pytest.raises(ValueError, match="darkest"):
        ShadowConfig(darkest=0.9, palest=0.5)
    with pytest.raises(ValueError, match="max_length"):
        ShadowConfig(max_length=0)


def test_a_scan_on_a_dark_board_has_no_shadow():
    lab, mask = _photo((-7, 0))
    seg = SimpleNamespace(labels=mask.astype(np.int32), lab=lab, background=BOARD)
    assert scan_shadow(seg) == pytest.approx((-7.0, 0.0), abs=1.0)
    dark = SimpleNamespace(labels=seg.labels, lab=lab * np.float32([0.3, 1, 1]), background=BOARD * [0.3, 1, 1])
    assert scan_shadow(dark) == (0.0, 0.0)        # L 26: dark print would pass for a shadow there
    assert scan_shadow(seg, ShadowConfig(enabled=False)) == (0.0, 0.0)
