import numpy as np
import pytest

from jigsolve.synth.scan import (ScanConfig, cast_shadow, coverage, degrade, invert_pose, parse_colour, rigid_pose,
                                 shelf_layout)


def test_coverage_integrates_to_the_area():
    sq = np.array([[10.3, 10.7], [40.3, 10.7], [40.3, 30.2], [10.3, 30.2]])
    a = coverage(sq, (50, 60), 4)
    assert a.sum() == pytest.approx(30.0 * 19.5, rel=0.01)
    assert a.min() >= 0 and a.max() <= 1
    assert 0 < a[20, 10] < 1  # the edge at x = 10.3 is anti-aliased


def test_pose_round_trip_and_mirror():
    T = rigid_pose(0.7, True, np.array([3.0, 4.0]), np.array([10.0, -2.0]))
    assert np.linalg.det(T[:, :2]) == pytest.approx(-1.0)
    Ti = invert_pose(T)
    p = np.array([5.0, 6.0])
    np.testing.assert_allclose(Ti[:, :2] @ (T[:, :2] @ p + T[:, 2]) + Ti[:, 2], p)


def test_shelf_layout_never_overlaps():
    rng = np.random.default_rng(0)
    sizes = rng.uniform(50, 150, (23, 2))
    pos, (w, h) = shelf_layout(sizes, 10.0, rng, per_row=5)
    boxes = np.hstack([pos, pos + sizes])
    assert boxes[:, 2].max() <= w and boxes[:, 3].max() <= h and boxes[:, :2].min() >= 0
    for i in range(len(boxes)):
        for j in range(i):
            a, b = boxes[i], boxes[j]
            assert a[2] <= b[0] or b[2] <= a[0] or a[3] <= b[1] or b[3] <= a[1]


def test_colours_and_config_errors():
    assert parse_colour("#ff8000") == (255, 128, 0)
    assert parse_colour("Green") == parse_colour("green")
    with pytest.raises(ValueError, match="unknown colour 'mauve'"):
        parse_colour("mauve")
    with pytest.raises(ValueError, match="px must be"):
        ScanConfig(px=10)
    with pytest.raises(ValueError, match="per-sheet"):
        ScanConfig(per_sheet=0)


def test_degrade_is_exact_without_noise_and_noisy_with_it():
    sheet = np.full((40, 50, 3), 100.4, np.float32)
    clean = degrade(sheet, ScanConfig(noise=0), np.random.default_rng(0))
    assert clean.dtype == np.uint8 and (clean == 100).all()
    noisy = degrade(sheet, ScanConfig(), np.random.default_rng(0))
    assert 1.0 < noisy.astype(float).std() < 10.0


def test_the_shadow_falls_beside_the_piece_along_its_angle():
    square = np.array([[30.0, 20.0], [60.0, 20.0], [60.0, 50.0], [30.0, 50.0]])
    sheet = np.full((70, 90, 3), 200.0, np.float32)
    cast_shadow(sheet, square, ScanConfig(shadow=8.0, shadow_darkness=0.5))   # cast along -x (180 degrees)
    grey = sheet[..., 0]
    assert grey[35, 26] == pytest.approx(100.0, abs=2)          # 4 px left of the piece: in the shadow
    assert grey[35, 16] == pytest.approx(200.0, abs=0.5)        # 14 px left: past it
    assert grey[35, 64] == pytest.approx(200.0, abs=0.5)        # right of the piece: none
    flat = np.full((70, 90, 3), 200.0, np.float32)
    cast_shadow(flat, square, ScanConfig())                     # no shadow by default
    assert (flat == 200.0).all()


def test_the_shadow_is_checked():
    with pytest.raises(ValueError, match="shadow must be"):
        ScanConfig(px=100, shadow=30)
    with pytest.raises(ValueError, match="shadow darkness"):
        ScanConfig(shadow_darkness=1.5)


def test_the_cut_edge_shows_the_cards_core():
    # The outermost pixels take the card's grey core: a white card's edge darker than its inside (the cue on a
    # scanner lid), black print's lighter (the cue on a black board, as on the real scans of toystory-48)
    from jigsolve.synth.scan import CORE_CARD, render_piece

    square = np.array([[20.0, 20.0], [80.0, 20.0], [80.0, 80.0], [20.0, 80.0]])
    cfg = ScanConfig(noise=1e-9)    # the rim on, the grain too faint to matter
    for colour in (236.0, 8.0):
        sheet = np.zeros((100, 100, 3), np.float32)
        render_piece(sheet, square, np.eye(3)[:2], np.full(3, colour, np.float32), None, None, cfg,
                     np.random.default_rng(0))
        edge, inside = sheet[50, 21, 0], sheet[50, 50, 0]    # the first whole pixel inside
        assert inside == pytest.approx(colour, abs=0.5)
        assert (edge - inside) / (CORE_CARD[0] - colour) > 0.15    # a part of the way to the core
        darkened_alone = np.zeros_like(sheet)
        render_piece(darkened_alone, square, np.eye(3)[:2], np.full(3, colour, np.float32), None, None,
                     ScanConfig(noise=1e-9, rim_core=0.0), np.random.default_rng(0))
        assert np.array_equal(sheet, darkened_alone) == (colour > 180)   # white fronts as they always were
