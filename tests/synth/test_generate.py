import xml.etree.ElementTree as ET

import cv2
import numpy as np
import pytest
from shapely.geometry import Polygon

from jigsolve.model import read_solution
from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, describe, make_synth
from jigsolve.synth.check import outline_errors
from jigsolve.synth.scan import apply_pose, load_picture, picture_map


@pytest.mark.parametrize("back", [False, True])
def test_truth_matches_the_images_within_one_pixel(back):
    synth = make_synth(SynthConfig(cut=CutConfig(3, 4), scan=ScanConfig(px=150, per_sheet=6, back=back), seed=11))
    area = {p.id: Polygon(p.outline).area for p in synth.truth.pieces}
    seen = 0
    for s in range(len(synth.sheets)):
        for pid, (e, found) in outline_errors(synth, s).items():
            seen += 1
            assert e.max() < 1.0, f"piece {pid}: boundary {e.max():.2f} px off its truth transform"
            assert Polygon(found).area == pytest.approx(area[pid], rel=0.02)  # the whole piece, not a fragment
    assert seen == 12


def test_the_outline_check_sees_a_wrong_transform():
    synth = make_synth(SynthConfig(cut=CutConfig(2, 2), scan=ScanConfig(px=100, per_sheet=4), seed=2))
    shifted = {pl.piece: pl.transform + [[0, 0, 1.5], [0, 0, 0]] for pl in synth.truth.puzzles[0].placements}
    worst = max(e.max() for e, _ in outline_errors(synth, 0, transforms=shifted).values())
    assert worst > 1.2


def test_counts_and_sheets(small_synth):
    info = describe(small_synth)
    assert info == {"pieces": 20, "puzzles": 1, "sheets": 2, "corner": 4, "edge": 10, "interior": 6}
    assert sorted(len(s.pieces) for s in small_synth.sheets) == [10, 10]
    assert len({p.id for p in small_synth.truth.pieces}) == 20
    one = make_synth(SynthConfig(cut=CutConfig(2, 3), scan=ScanConfig(px=80, per_sheet=1)))
    assert len(one.sheets) == 6 and all(len(s.pieces) == 1 for s in one.sheets)


def test_pieces_on_a_sheet_never_overlap_and_stay_inside(small_synth):
    by_source = {}
    for p in small_synth.truth.pieces:
        by_source.setdefault(p.source, []).append(Polygon(p.outline).buffer(0))
    for sheet in small_synth.sheets:
        polys = by_source[sheet.name]
        w, h = sheet.size
        for i, a in enumerate(polys):
            x0, y0, x1, y1 = a.bounds
            assert x0 > 0 and y0 > 0 and x1 < w - 1 and y1 < h - 1
            for b in polys[:i]:
                assert a.distance(b) > 5.0


def test_truth_corners_and_kinds(small_synth):
    for p in small_synth.truth.pieces:
        # counter-clockwise on screen (y down) means a negative shoelace area
        x, y = p.corners[:, 0], p.corners[:, 1]
        assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) < 0
        side = np.linalg.norm(np.diff(p.corners, axis=0, append=p.corners[:1]), axis=1)
        assert np.all(np.abs(side / 120 - 1) < 0.15)
    rotations = [pl.rotation_deg for pl in small_synth.truth.puzzles[0].placements]
    assert np.ptp(rotations) > 180  # random turns over the full circle


def test_reproducible_from_the_seed():
    cfg = SynthConfig(cut=CutConfig(2, 3), scan=ScanConfig(px=80, per_sheet=6), seed=5)
    a, b = make_synth(cfg), make_synth(cfg)
    np.testing.assert_array_equal(a.render_sheet(0), b.render_sheet(0))
    c = make_synth(SynthConfig(cut=CutConfig(2, 3), scan=ScanConfig(px=80, per_sheet=6), seed=6))
    assert not np.array_equal(a.cuts[0].grid, c.cuts[0].grid)
    # scan options never change the cut
    d = make_synth(SynthConfig(cut=CutConfig(2, 3), scan=ScanConfig(px=80, per_sheet=6, noise=0), seed=5))
    np.testing.assert_array_equal(a.cuts[0].piece_outline(1, 1), d.cuts[0].piece_outline(1, 1))


def test_several_puzzles_mixed():
    synth = make_synth(SynthConfig(cut=CutConfig(2, 3), scan=ScanConfig(px=80, per_sheet=5), puzzles=3, seed=2))
    assert len(synth.truth.puzzles) == 3
    assert len(synth.truth.pieces) == 18
    for pz in synth.truth.puzzles:
        assert sorted((pl.row, pl.col) for pl in pz.placements) == [(r, c) for r in range(2) for c in range(3)]
    sheets_of = [{p.source for p in synth.truth.pieces if p.id in {pl.piece for pl in pz.placements}}
                 for pz in synth.truth.puzzles]
    assert any(a & b for a in sheets_of for b in sheets_of if a is not b)  # puzzles share sheets


def test_back_scans_are_mirrored():
    synth = make_synth(SynthConfig(cut=CutConfig(2, 2), scan=ScanConfig(px=80, back=True), seed=1))
    assert all(pl.mirrored for pl in synth.truth.puzzles[0].placements)
    front = make_synth(SynthConfig(cut=CutConfig(2, 2), scan=ScanConfig(px=80), seed=1))
    assert not any(pl.mirrored for pl in front.truth.puzzles[0].placements)


def test_printed_picture_follows_the_truth_transform():
    synth = make_synth(SynthConfig(cut=CutConfig(2, 3), scan=ScanConfig(px=100, per_sheet=6, picture="astronaut",
                                                                         noise=0), seed=4))
    img = synth.render_sheet(0).astype(float)
    pic = load_picture("astronaut").astype(float)
    to_pic = picture_map(pic.shape, 300, 200)
    transform = {pl.piece: pl.transform for pl in synth.truth.puzzles[0].placements}
    diffs = []
    for p in synth.truth.pieces:
        x, y = np.round(p.centroid).astype(int)
        u, v = apply_pose(to_pic, apply_pose(transform[p.id], np.array([[x, y]], float)))[0]
        diffs.append(np.abs(img[y, x] - pic[int(round(v)), int(round(u))]).max())
    assert np.median(diffs) < 12


def test_write_files(tmp_path, small_synth):
    paths = small_synth.write(tmp_path)
    assert [p.name for p in paths] == ["scan_001.png", "scan_002.png"]
    img = cv2.imread(str(paths[0]))
    assert img.shape[:2][::-1] == small_synth.sheets[0].size
    truth = read_solution(tmp_path / "ground_truth.json")
    assert len(truth.pieces) == 20 and truth.puzzles[0].rows == 4
    svg = ET.parse(tmp_path / "cut.svg").getroot()
    paths_in_svg = svg.findall(".//{http://www.w3.org/2000/svg}path")
    inner = 3 * 5 + 4 * 4
    assert len(paths_in_svg) == inner + 1  # every inner cut once, plus the frame
    assert svg.get("width").endswith("mm")


def test_parallel_writing_gives_the_same_images(tmp_path):
    synth = make_synth(SynthConfig(cut=CutConfig(2, 3), scan=ScanConfig(px=60, per_sheet=2), seed=8))
    a, b = tmp_path / "a", tmp_path / "b"
    synth.write(a, workers=1)
    synth.write(b, workers=2)
    for name in ["scan_001.png", "scan_002.png", "scan_003.png", "ground_truth.json", "cut.svg"]:
        assert (a / name).read_bytes() == (b / name).read_bytes()
