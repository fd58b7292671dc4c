import cv2
import numpy as np
import pytest

from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
from jigsolve.vision.contour import resample_closed, resample_open, signed_area
from jigsolve.vision.corners import find_breakpoints
from jigsolve.vision.sides import classify_side, split_sides


@pytest.fixture(scope="module")
def cut_piece():
    """The true outline of an interior piece with tabs and blanks, 200 px a cell, CCW on screen."""
    synth = make_synth(SynthConfig(cut=CutConfig(4, 4), scan=ScanConfig(px=200), seed=5))
    cut = synth.cuts[0]
    outline = resample_closed(cut.piece_outline(1, 2, 800) * 200, 1.0)
    return outline, cut.piece_corners(1, 2) * 200, cut.side_kinds(1, 2)


def test_breakpoints_of_a_true_outline(cut_piece):
    outline, corners, _ = cut_piece
    assert signed_area(outline) < 0
    bp = find_breakpoints(outline)
    k = int(np.argmin(np.linalg.norm(bp.points - corners[0], axis=1)))
    err = np.linalg.norm(np.roll(bp.points, -k, axis=0) - corners, axis=1)
    assert err.max() < 0.015 * 200


def test_rounded_corners_are_found_by_line_fits():
    # A worn square piece: corners rounded with radius 8 px (4 % of the side); the corner is where
    # the sides meet.
    img = np.zeros((320, 320), np.uint8)
    cv2.rectangle(img, (60, 60), (260, 260), 255, -1)
    k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (17, 17))
    img = cv2.morphologyEx(img, cv2.MORPH_OPEN, k)
    cs, _ = cv2.findContours(img, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    pts = resample_closed(cs[0][:, 0, :].astype(float), 1.0)
    if signed_area(pts) > 0:
        pts = pts[::-1]
    bp = find_breakpoints(pts)
    want = np.array([[60, 60], [60, 260], [260, 260], [260, 60]], float)
    for c in bp.points:
        assert np.linalg.norm(want - c, axis=1).min() < 2.5


def test_sides_split_and_classified(cut_piece):
    outline, corners, kinds = cut_piece
    bp = find_breakpoints(outline)
    sides = split_sides(outline, bp.index)
    assert len(sides) == 4
    for a, s in enumerate(sides):
        np.testing.assert_allclose(s[-1], sides[(a + 1) % 4][0])  # consecutive sides share a corner
    k = int(np.argmin(np.linalg.norm(bp.points - corners[0], axis=1)))
    got = [classify_side(s, bp.points) for s in sides]
    assert [got[(i + k) % 4] for i in range(4)] == kinds


def test_flat_side_and_equal_arclength():
    line = np.stack([np.linspace(0, 100, 50), 0.01 * np.sin(np.linspace(0, 6, 50))], axis=1)
    quad = np.array([[0, 0], [100, 0], [100, 100], [0, 100]], float)
    assert classify_side(line, quad) == "flat"
    r = resample_open(np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 7.0]]), 11)
    np.testing.assert_allclose(np.linalg.norm(np.diff(r, axis=0), axis=1), 1.0)


def test_no_corners_in_a_circle():
    t = np.linspace(0, 2 * np.pi, 600, endpoint=False)
    circle = np.stack([100 * np.cos(t), -100 * np.sin(t)], axis=1)
    with pytest.raises(ValueError, match="corners"):
        find_breakpoints(circle)


@pytest.mark.slow
@pytest.mark.parametrize("image, centre", [("04.jpg", (1363, 1851)), ("03.jpg", (1351, 754))])
def test_edge_pieces_whose_tabs_look_like_corners_keep_their_straight_side(shared_data, image, centre):
    # tart-324: two edge pieces (checked by eye) whose tab tips made a bigger rectangle than their true
    # corners; the straight-side bonus keeps the true corners, so the frame has its 64 edge pieces.
    from jigsolve.vision import extract_pieces

    res = extract_pieces([str(shared_data / "tart-324" / image)])
    piece = min(res.solution.pieces, key=lambda p: np.hypot(p.centroid[0] - centre[0], p.centroid[1] - centre[1]))
    assert np.hypot(piece.centroid[0] - centre[0], piece.centroid[1] - centre[1]) < 20
    assert piece.kind == "edge", [s.kind for s in piece.sides]


def test_straight_runs_between_corner_candidates_as_one_pair_at_a_time():
    from jigsolve.vision.corners import _straight_pairs

    def one_at_a_time(p, cand, max_dev, min_chord, trim):
        n, out = len(p), np.zeros((len(cand), len(cand)), bool)
        for a in range(len(cand)):
            for b in range(len(cand)):
                i, j = (cand[a] + trim[a]) % n, (cand[b] - trim[b]) % n
                span = (j - i) % n
                L = float(np.linalg.norm(p[j] - p[i]))
                if a == b or span > 0.45 * n or span < 3 or (cand[b] - cand[a]) % n < trim[a] + trim[b] \
                        or L < max(min_chord, 1e-9):
                    continue
                normal = np.array([-(p[j] - p[i])[1], (p[j] - p[i])[0]]) / L
                seg = p[np.arange(i, i + span + 1) % n]
                out[a, b] = np.abs((seg - seg[0]) @ normal).max() <= max_dev * L
        return out

    rng = np.random.default_rng(5)
    t = np.linspace(0, 2 * np.pi, 300, endpoint=False)
    square = np.stack([np.clip(1.6 * np.cos(t), -1, 1), np.clip(1.6 * np.sin(t), -1, 1)], axis=1) * 100
    square += rng.normal(0, 0.5, square.shape)
    corners = np.array([37, 112, 187, 262])   # the square's corners: its four sides run straight between them
    straight = 0
    for cand in [corners] + [np.sort(rng.choice(len(square), k, replace=False)) for k in (4, 9, 14, 14)]:
        for trim in (np.zeros(len(cand), int), rng.integers(0, 4, len(cand))):
            ref = one_at_a_time(square, cand, 0.04, 40.0, trim)
            np.testing.assert_array_equal(_straight_pairs(square, cand, 0.04, 40.0, trim=trim), ref)
            straight += ref.sum()
    assert one_at_a_time(square, corners, 0.04, 40.0, np.zeros(4, int)).sum() == 4 and straight > 8
