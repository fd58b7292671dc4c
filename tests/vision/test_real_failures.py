"""Failure classes of real scans mended in issue 19, each on a crop of the scan that failed (fast)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from jigsolve.files import write_image
from jigsolve.vision import CornerConfig, SegmentConfig, VisionConfig, extract_pieces, read_image


def _crop(path, x, y, rx, ry, out):
    rgb = read_image(str(path))
    write_image(out, rgb[y - ry:y + ry, x - rx:x + rx])
    return str(out)


def _centre_piece(res, rx, ry):
    return min(res.solution.pieces, key=lambda p: np.hypot(p.centroid[0] - rx, p.centroid[1] - ry))


@pytest.fixture(scope="module")
def owl_scan(shared_data):
    # owl-300 01.jpg: white print meets the pale mint board on many pieces; before, it cut them into parts
    # (293 of 300 pieces found in the folder, no corner piece)
    return str(shared_data / "owl-300" / "01.jpg")


def _area(outline):
    x, y = outline[:, 0], outline[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, 1)) - np.dot(y, np.roll(x, 1))))


def _fragments(res):
    return [r for r in res.solution.rejected if r["reason"].startswith("too small")]


def test_white_print_on_a_pale_board_keeps_the_pieces_whole(owl_scan):
    res = extract_pieces([owl_scan])
    assert not _fragments(res)
    assert len(res.solution.pieces) == 40   # counted on the scan: 8 rows of 5, none touching the border


def test_without_the_white_print_cue_the_pieces_fall_apart(owl_scan):
    res = extract_pieces([owl_scan], VisionConfig(segment=SegmentConfig(tint_floor=0.0)))
    assert len(_fragments(res)) >= 10   # the parts beyond the white print, each rejected as too small


def _fraying(outline) -> float:
    """An outline's length over that of its moving average over 31 points: 1.15-1.2 for a whole piece's turns."""
    pts = np.asarray(outline, float)
    k = 15
    padded = np.concatenate([pts[-k:], pts, pts[:k]])
    smooth = np.stack([np.convolve(padded[:, i], np.ones(2 * k + 1) / (2 * k + 1), "valid") for i in range(2)], 1)

    def length(p):
        return float(np.linalg.norm(np.diff(np.vstack([p, p[:1]]), axis=0), axis=1).sum())

    return length(pts) / length(smooth)


@pytest.fixture(scope="module")
def owl_cracks(shared_data):
    # owl-300 05.jpg: where white print meets black print at the cut, their blend is the board's colour
    return str(shared_data / "owl-300" / "05.jpg")


def test_cracks_where_white_print_meets_dark_print_are_sealed(owl_cracks):
    res = extract_pieces([owl_cracks])
    assert len(res.solution.pieces) == 40
    assert max(_fraying(p.outline) for p in res.solution.pieces) < 1.22


@pytest.mark.slow
def test_without_the_seal_the_outlines_fray_into_the_print(owl_cracks):
    res = extract_pieces([owl_cracks], VisionConfig(segment=SegmentConfig(seal_radius=0)))
    assert sum(_fraying(p.outline) > 1.22 for p in res.solution.pieces) >= 3   # 4 measured, up to 1.29


@pytest.fixture
def shining_crop(shared_data, tmp_path):
    # shining-500 05.jpg: a corner piece of the puzzle, its outer corner rounded (radius about 0.3 of its size)
    return _crop(shared_data / "shining-500" / "05.jpg", 1176, 2500, 200, 200, tmp_path / "shining.png")


def test_a_rounded_corner_is_found(shining_crop):
    res = extract_pieces([shining_crop])
    piece = _centre_piece(res, 200, 200)
    assert piece.kind == "corner"
    assert [s.kind for s in piece.sides].count("flat") == 2
    # the corner lies where the two straight sides' lines meet, off the rounded outline
    xs, ys = piece.corners[:, 0], piece.corners[:, 1]
    assert xs.min() == pytest.approx(piece.outline[:, 0].min(), abs=8)
    assert ys.min() == pytest.approx(piece.outline[:, 1].min(), abs=8)


def test_without_the_longer_arc_the_rounded_corner_is_rejected(shining_crop):
    res = extract_pieces([shining_crop], VisionConfig(corners=CornerConfig(round_max_angle=0.0)))
    reasons = [r["reason"] for r in res.solution.rejected]
    assert any(r.startswith("corners do not form a rectangle") for r in reasons), reasons


def test_a_scan_without_contrast_is_named_with_its_numbers(tmp_path):
    rng = np.random.default_rng(0)
    board = np.full((600, 800, 3), 120.0)
    board[200:400, 300:500] += 3          # a "piece" three grey levels off the board
    path = tmp_path / "faint.png"
    write_image(path, np.clip(board + rng.normal(0, 2, board.shape), 0, 255).astype(np.uint8))
    res = extract_pieces([str(path)])
    (line,) = [w for w in res.warnings if "cannot be told from the background" in w]
    assert line.startswith(str(path)) and "differ from it by" in line and "varies by" in line


def test_real_scans_have_contrast(shared_data):
    from jigsolve.vision.segment import contrast, segment

    piece, board = contrast(segment(read_image(str(shared_data / "animals-513" / "01.jpg"))))
    assert piece > VisionConfig().min_contrast * board   # the lowest ratio of the real sets, 4.2


def test_both_sides_of_the_same_pieces_are_solved_once(shared_data):
    # atsmon-varon-572: each Nf.jpg scan's pieces turned over where they lie, scanned again as Nb.jpg
    folder = shared_data / "atsmon-varon-572"
    res = extract_pieces([str(folder / "10b.jpg"), str(folder / "10f.jpg")])
    (pair,) = res.solution.stats["vision"]["two_sided"]
    assert pair["front"].endswith("10f.jpg") and pair["back"].endswith("10b.jpg") and pair["pieces"] == 30
    assert {p.source for p in res.solution.pieces} == {str(folder / "10f.jpg")} and len(res.solution.pieces) == 30
    backs = [r for r in res.solution.rejected if r["reason"].startswith("the back of piece")]
    assert len(backs) == 30 and all(r["source"].endswith("10b.jpg") for r in backs)
    assert any("both sides of 30 pieces" in w for w in res.warnings)


def test_scans_of_different_pieces_are_no_twins(shared_data):
    # horses-numbered-104: 12 pieces a scan on the same grid layout; the layouts agree, the shapes do not
    folder = shared_data / "horses-numbered-104"
    res = extract_pieces([str(folder / "1.png"), str(folder / "2.png")], VisionConfig(back=False))
    assert res.solution.stats["vision"]["two_sided"] == [] and len(res.solution.pieces) == 24


def test_a_mirrored_piece_is_its_twin_and_no_other(small_synth, tmp_path):
    from types import SimpleNamespace

    from jigsolve.vision.twosided import mirrored_shape_costs, side_profiles

    small_synth.write(tmp_path)
    pieces = list(extract_pieces([str(p) for p in sorted(tmp_path.glob("scan_*.png"))]).solution.pieces)
    rng = np.random.default_rng(1)

    def turned_over(p):   # its back as a scan shows it: mirrored, turned, the sides in the other order
        a = rng.uniform(0, 2 * np.pi)
        R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
        sides = [SimpleNamespace(points=(np.asarray(s.points)[::-1] * (-1, 1)) @ R.T) for s in reversed(p.sides)]
        return SimpleNamespace(sides=sides[1:] + sides[:1])

    fronts = np.array([side_profiles(p) for p in pieces])
    backs = np.array([side_profiles(turned_over(p)) for p in pieces])
    cost = mirrored_shape_costs(fronts, backs)
    assert (cost.argmin(axis=1) == np.arange(len(pieces))).all()
    assert np.diag(cost).max() < 1e-9


def test_a_rounded_corner_on_a_trapezoid_piece_keeps_both_straight_sides(shared_data, tmp_path):
    # shining-500 08.jpg: its rounded corner joins two straight sides, and its lower side slants 20 degrees,
    # so a tab's foot made a squarer quadrilateral than the true corner
    crop = _crop(shared_data / "shining-500" / "08.jpg", 1238, 2106, 200, 200, tmp_path / "trapezoid.png")
    piece = _centre_piece(extract_pieces([crop]), 200, 200)
    assert piece.kind == "corner"
    # the lower right corner is the end of the straight right side, not the tab's foot below it
    assert max(piece.corners[:, 0]) > piece.outline[:, 0].max() - 3


@pytest.mark.slow
def test_synthetic_fronts_and_backs_pair_piece_by_piece(tmp_path):
    # the same cut, seed and layout rendered as fronts (a picture) and as backs: ground truth for the pairs
    from jigsolve.model import read_solution
    from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
    from jigsolve.vision import collect_inputs

    for side, back, picture in (("front", False, "coffee"), ("back", True, "plain")):
        scan = ScanConfig(px=150, per_sheet=12, back=back, picture=picture, background="darkgrey")
        make_synth(SynthConfig(cut=CutConfig(6, 8), scan=scan, seed=3)).write(tmp_path / side)
    res = extract_pieces(collect_inputs([str(tmp_path / "front"), str(tmp_path / "back")])[0])
    assert len(res.solution.stats["vision"]["two_sided"]) == 4 and len(res.solution.pieces) == 48
    assert all("/front/" in p.source for p in res.solution.pieces)

    def cell_of(truth_dir, source, centroid):
        truth = read_solution(truth_dir / "ground_truth.json")
        where = {pl.piece: (pl.row, pl.col) for pl in truth.puzzles[0].placements}
        mine = [p for p in truth.pieces if Path(p.source).name == Path(source).name]
        best = min(mine, key=lambda p: np.hypot(*(np.array(p.centroid) - centroid)))
        return where[best.id]

    by_id = {p.id: p for p in res.solution.pieces}
    backs = [r for r in res.solution.rejected if r["reason"].startswith("the back of piece")]
    assert len(backs) == 48
    for r in backs:
        front = by_id[int(r["reason"].split()[4])]
        assert cell_of(tmp_path / "back", r["source"], r["centroid"]) == \
            cell_of(tmp_path / "front", front.source, front.centroid)




@pytest.fixture(scope="module")
def pink_scan(shared_data):
    # pokemon-pink puzzle3_03.jpg: an edge piece whose tab carries a pink berry on the pink board; the
    # threshold (Otsu's over the whole scan) cut the berry off, and its sides came out tab, tab, tab, flat
    return str(shared_data / "pokemon-pink" / "puzzle3_03.jpg")


def _berry_piece(res):
    return _centre_piece(res, 1453, 1873)


def test_print_in_the_board_colour_stays_in_the_piece(pink_scan):
    res = extract_pieces([pink_scan])
    assert len(res.solution.pieces) == 20
    assert sorted(s.kind for s in _berry_piece(res).sides) == ["blank", "flat", "tab", "tab"]


@pytest.mark.slow
def test_without_the_faint_print_cue_the_outline_bites_in(pink_scan):
    on = _berry_piece(extract_pieces([pink_scan]))
    off = _berry_piece(extract_pieces([pink_scan], VisionConfig(segment=SegmentConfig(faint_noise=0.0))))
    assert sorted(s.kind for s in off.sides) == ["flat", "tab", "tab", "tab"]
    assert _area(off.outline) < 0.9 * _area(on.outline)   # the berry, about a sixth of the piece


@pytest.mark.slow
def test_plain_scans_are_no_front_and_back(tmp_path):
    # the generator's different pieces, mirrored, look as alike as a photo's twins (84 small scans of a plain
    # 25 x 40 paired 4 scans falsely): a front shows more colour than its back, two plain scans are no pair
    from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
    from jigsolve.vision import collect_inputs
    from jigsolve.vision.twosided import TwinConfig

    for side, back in (("front", False), ("back", True)):
        scan = ScanConfig(px=150, per_sheet=12, back=back, picture="plain", background="darkgrey")
        make_synth(SynthConfig(cut=CutConfig(6, 8), scan=scan, seed=3)).write(tmp_path / side)
    inputs = collect_inputs([str(tmp_path / "front"), str(tmp_path / "back")])[0]
    assert extract_pieces(inputs).solution.stats["vision"]["two_sided"] == []
    # without the colour test the shapes and layouts alone pair them
    no_gate = VisionConfig(twins=TwinConfig(front_contrast=1e-9))
    assert len(extract_pieces(inputs, no_gate).solution.stats["vision"]["two_sided"]) == 4


@pytest.fixture
def wavy_crop(shared_data, tmp_path):
    # shining-500 02.jpg: a wavy piece whose left blank's lower mouth turns as sharply as a corner; the true
    # corner below it is blunter.  Before, the corners were put at the mouth (its left side was the blank alone)
    return _crop(shared_data / "shining-500" / "02.jpg", 1874, 245, 200, 200, tmp_path / "wavy.png")


def _nearest_corner(piece, x, y):
    return float(np.min(np.hypot(piece.corners[:, 0] - x, piece.corners[:, 1] - y)))


def test_a_blank_mouth_is_no_corner(wavy_crop):
    piece = _centre_piece(extract_pieces([wavy_crop]), 200, 200)
    assert _nearest_corner(piece, 102, 313) < 12      # the piece's true lower-left corner (crop px)
    assert _nearest_corner(piece, 97, 240) > 40       # the blank's mouth


def test_without_the_sides_ends_the_blank_mouth_is_taken(wavy_crop):
    cfg = VisionConfig(corners=CornerConfig(weight_ends=0.0))
    piece = _centre_piece(extract_pieces([wavy_crop], cfg), 200, 200)
    assert _nearest_corner(piece, 97, 240) < 12


def test_the_drop_shadow_of_a_phone_photo_is_measured_and_taken_off(owl_scan):
    from jigsolve.vision.shadow import ShadowConfig

    res = extract_pieces([owl_scan])
    dx, dy = res.blobs[0].shadow
    assert -9 <= dx <= -5 and abs(dy) <= 2     # the band on the pieces' left sides is 6-8 px wide on this photo
    assert res.solution.stats["vision"]["shadows_px"] == {owl_scan: [dx, dy]}
    off = extract_pieces([owl_scan], VisionConfig(shadow=ShadowConfig(enabled=False)))
    assert off.blobs[0].shadow == (0.0, 0.0)
    lost = [_area(a.outline) / _area(b.outline) for a, b in zip(res.solution.pieces, off.solution.pieces)]
    assert 0.93 < float(np.median(lost)) < 0.98   # a band of about 7 px off a piece about 250 px wide, and
    #                                                the tabs' heads along their backs


@pytest.fixture(scope="module")
def owl_bay(shared_data):
    # owl-300 04.jpg: a pale blue stripe in the board's colour runs to the cut below a sharp tip of a piece; the
    # mask had a bay there, the tip hung on by a neck, and the drop shadow's removal cut it off, so that the
    # corner at the tip was put 50 px below it and two of the piece's sides matched nothing.  (On a crop the
    # board's colour is measured otherwise, and the tip parts from the piece at the white stripe beside it.)
    return str(shared_data / "owl-300" / "04.jpg")


def _tip_distance(res) -> tuple[float, float]:
    """How far the piece's outline and its nearest corner lie from the sharp tip (at 712, 1412 on the scan)."""
    p = _centre_piece(res, 618, 1552)
    tip = np.array([712.0, 1412.0])
    return (float(np.linalg.norm(np.asarray(p.outline) - tip, axis=1).min()),
            float(np.linalg.norm(np.asarray(p.corners) - tip, axis=1).min()))


def test_a_bay_of_print_in_the_board_colour_is_sealed(owl_bay):
    outline, corner = _tip_distance(extract_pieces([owl_bay]))
    assert outline < 5 and corner < 2


@pytest.mark.slow
def test_without_sealing_the_bay_the_tip_is_cut_off(owl_bay):
    outline, corner = _tip_distance(extract_pieces([owl_bay], VisionConfig(segment=SegmentConfig(bay_mouth=0.0))))
    assert outline > 30 and corner > 30
