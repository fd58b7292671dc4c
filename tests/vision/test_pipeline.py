
from pathlib import Path

import cv2
import numpy as np
import pytest

from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
from jigsolve.vision import VisionConfig, collect_inputs, extract_pieces
from jigsolve.evaluate import vision_accuracy


@pytest.fixture(scope="module")
def synth_set(tmp_path_factory):
    out = tmp_path_factory.mktemp("synth")
    synth = make_synth(SynthConfig(cut=CutConfig(4, 5), scan=ScanConfig(px=160, per_sheet=10), seed=12))
    synth.write(out)
    return synth, out


def test_synthetic_pieces_found_with_accurate_corners_and_classes(synth_set):
    synth, out = synth_set
    sources, errors = collect_inputs([str(out)])
    assert errors == [] and len(sources) == 2  # ground_truth.json and cut.svg are skipped
    res = extract_pieces(sources)
    acc = vision_accuracy(res.solution, synth.truth, truth_dir=out)
    assert acc.found == 20 and len(res.solution.pieces) == 20 and res.solution.rejected == ()
    assert acc.corners_within == 1.0           # every corner within 1.5 % of the side
    assert acc.classes_right == 20             # all side classes right
    kinds = [p.kind for p in res.solution.pieces]
    assert (kinds.count("corner"), kinds.count("edge"), kinds.count("interior")) == (4, 10, 6)


def test_every_side_is_sampled_in_counter_clockwise_order(synth_set):
    _, out = synth_set
    res = extract_pieces(collect_inputs([str(out)])[0], VisionConfig())
    p = res.solution.pieces[0]
    for k, s in enumerate(p.sides):
        assert s.points.shape == (64, 2) and s.arclength > 0
        np.testing.assert_allclose(s.points[0] + p.centroid, p.corners[k], atol=1.5)


def test_bad_inputs_are_reported_and_the_rest_processed(tmp_path, synth_set):
    _, out = synth_set
    (tmp_path / "notes.png").write_text("not an image")
    blank = np.full((200, 300, 3), 30, np.uint8)
    cv2.imwrite(str(tmp_path / "empty.png"), blank)
    # a piece cut off by the image border, a label of text, and a big sheet of paper
    sheet = cv2.imread(str(out / "scan_001.png"))
    h, w = sheet.shape[:2]
    cut = sheet[:, : w // 3 + 20].copy()
    cv2.imwrite(str(tmp_path / "cut.png"), cut)
    sources = [str(tmp_path / "notes.png"), str(tmp_path / "empty.png"), str(out / "scan_002.png"),
               str(tmp_path / "missing.png")]
    found, errors = collect_inputs(sources)
    assert any("missing.png: no such file" in e for e in errors)
    res = extract_pieces(found + [str(tmp_path / "cut.png")])
    assert any("notes.png: not a readable image" in e for e in res.errors)
    assert any("empty.png: no pieces found" in w for w in res.warnings)
    assert len([p for p in res.solution.pieces if p.source.endswith("scan_002.png")]) == 10
    reasons = [r["reason"] for r in res.solution.rejected]
    assert any("image border" in r for r in reasons)


def test_a_label_and_an_assembled_photo_are_rejected(tmp_path, synth_set):
    _, out = synth_set
    sheet = cv2.imread(str(out / "scan_001.png"))
    h, w = sheet.shape[:2]
    big = np.zeros((h + 900, w + 200, 3), np.uint8)
    big[:] = sheet[2, 2]
    big[:h, :w] = sheet
    cv2.putText(big, "jigsolve", (40, h + 120), cv2.FONT_HERSHEY_SIMPLEX, 2.0, (235, 235, 230), 6)
    cv2.rectangle(big, (40, h + 250), (40 + 3 * 160, h + 250 + 3 * 160), (230, 230, 226), -1)  # a photo
    cv2.imwrite(str(tmp_path / "extra.png"), big)
    res = extract_pieces([str(tmp_path / "extra.png"), str(out / "scan_002.png")])
    assert len(res.solution.pieces) == 20
    reasons = " | ".join(r["reason"] for r in res.solution.rejected)
    assert "too large" in reasons and ("too small" in reasons or "corners" in reasons)
    assert len(res.solution.rejected) >= 2


def _kinds(pieces):
    kinds = [p.kind for p in pieces]
    return kinds.count("corner"), kinds.count("edge"), kinds.count("interior")


@pytest.mark.slow
@pytest.mark.parametrize("folder, expected", [
    ("toystory-48", (4, 20, 24)),
    ("horses-numbered-104", (4, 34, 66)),
])
def test_real_scans_give_the_grids_counts(shared_data, folder, expected):
    res = extract_pieces(collect_inputs([str(shared_data / folder)])[0])
    assert _kinds(res.solution.pieces) == expected
    assert res.solution.rejected == ()


@pytest.mark.slow
def test_the_same_pieces_scanned_three_ways_give_the_same_classes(shared_data):
    def classes(folder):
        res = extract_pieces(collect_inputs([str(shared_data / folder)])[0])
        return sorted(min("".join(s.kind[0] for s in p.sides[i:] + p.sides[:i]) for i in range(4))
                      for p in res.solution.pieces)
    a = classes("blue-9-300dpi")
    assert len(a) == 9
    assert a == classes("blue-9-600dpi") == classes("blue-9-blackbg")


def test_back_scans_mirror_to_the_fronts(tmp_path):
    from jigsolve.score import match_pieces
    from jigsolve.vision import front_view_sides

    def run(back):
        out = tmp_path / ("back" if back else "front")
        synth = make_synth(SynthConfig(cut=CutConfig(3, 3), scan=ScanConfig(px=140, per_sheet=9, back=back), seed=3))
        synth.write(out)
        res = extract_pieces(collect_inputs([str(out)])[0], VisionConfig(back=back))
        match = match_pieces(res.solution, synth.truth, truth_dir=out)
        cell = {pl.piece: (pl.row, pl.col) for pl in synth.truth.puzzles[0].placements}
        return {cell[match[p.id]]: p for p in res.solution.pieces}

    front, back = run(False), run(True)
    assert len(front) == len(back) == 9
    assert all(p.back for p in back.values()) and not any(p.back for p in front.values())
    for c, fp in front.items():
        fs = [s.kind for s in fp.sides]
        bs = [s.kind for s in front_view_sides(back[c])]
        assert any(bs[k:] + bs[:k] == fs for k in range(4)), (c, fs, bs)
        # the mirrored side shapes turn the same way as the front's: same signed area
        def area(sides):
            pts = np.concatenate([s.points for s in sides])
            x, y = pts[:, 0], pts[:, 1]
            return 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
        assert area(front_view_sides(back[c])) == pytest.approx(area(fp.sides), rel=0.03)


@pytest.mark.slow
def test_parallel_segmentation_gives_the_same_pieces(synth_set):
    _, out = synth_set
    sources = collect_inputs([str(out)])[0]
    a = extract_pieces(sources, workers=1).solution
    b = extract_pieces(sources, workers=2).solution
    _same_pieces(a, b)


def _same_pieces(a, b):
    assert [(p.id, p.source) for p in a.pieces] == [(p.id, p.source) for p in b.pieces]
    assert a.rejected == b.rejected
    for p, q in zip(a.pieces, b.pieces):
        np.testing.assert_array_equal(p.corners, q.corners)
        np.testing.assert_array_equal(p.outline, q.outline)
        assert [s.kind for s in p.sides] == [s.kind for s in q.sides]
        for s, t in zip(p.sides, q.sides):
            np.testing.assert_array_equal(s.points, t.points)


@pytest.mark.slow
def test_a_dask_cluster_gives_the_local_pieces_from_the_images_bytes(synth_set, tmp_path):
    distributed = pytest.importorskip("distributed")
    from jigsolve.vision.pipeline import piece_from_blob

    _, out = synth_set
    sources = collect_inputs([str(out)])[0] + [str(tmp_path / "missing.png")]
    local = extract_pieces(sources)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            remote = extract_pieces(sources, dask_address=client)
    _same_pieces(local.solution, remote.solution)
    assert remote.errors == local.errors and len(remote.errors) == 1 and "missing.png" in remote.errors[0]
    # the pieces made in each scan's worker are those made from the blobs afterwards
    blob = next(b for b in remote.blobs if b.made is not None and b.made[0] is not None)
    made = piece_from_blob(blob, 0, VisionConfig())
    np.testing.assert_array_equal(made.corners, blob.made[0].corners)


def test_photos_of_the_assembled_puzzle_or_the_box_are_left_out_of_a_folder_by_name(tmp_path):
    from jigsolve.vision.pipeline import skipped_in_folders

    for name in ("scan_1.png", "assembled.jpg", "box.jpg", "solver_output_solved.jpg", "boxer.png", "notes.txt"):
        (tmp_path / name).write_bytes(b"")
    found, errors = collect_inputs([str(tmp_path)])
    assert [Path(f).name for f in found] == ["boxer.png", "scan_1.png"] and not errors
    lines = skipped_in_folders([str(tmp_path)])
    assert len(lines) == 3 and all("left out" in line for line in lines)
    assert any("assembled puzzle" in line for line in lines)
    # named on the command line, it is an input like any other
    assert collect_inputs([str(tmp_path / "assembled.jpg")]) == ([str(tmp_path / "assembled.jpg")], [])


def test_the_set_shows_wrong_corners_before_matching(small_synth, tmp_path):
    from dataclasses import replace

    from jigsolve.model import Side
    from jigsolve.vision.pipeline import plausibility

    small_synth.write(tmp_path)
    pieces = list(extract_pieces(collect_inputs([str(tmp_path)])[0]).solution.pieces)
    stats, warnings = plausibility(pieces)
    assert stats == {"tab_blank_surplus": 0, "corners_suspect": []} and not warnings
    # one piece's corners pulled halfway to its centre, and five blanks read as tabs
    p = pieces[7]
    shrunk = replace(p, corners=0.5 * (p.corners + np.array(p.centroid)))
    blanks = [(i, k) for i, q in enumerate(pieces) for k, s in enumerate(q.sides) if s.kind == "blank"][:5]
    wrong = list(pieces)
    wrong[7] = shrunk
    for i, k in blanks:
        sides = list(wrong[i].sides)
        sides[k] = Side("tab", points=sides[k].points, arclength=sides[k].arclength)
        wrong[i] = replace(wrong[i], sides=tuple(sides))
    stats, warnings = plausibility(wrong)
    assert stats["corners_suspect"] == [p.id] and stats["tab_blank_surplus"] == 10
    assert len(warnings) == 2 and "10 more tabs than blanks" in warnings[0] and str(p.id) in warnings[1]
