"""The cut edge as a second segmentation cue (vision.cut_edge), on drawn scans and one generated sheet."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
from jigsolve.vision import collect_inputs, extract_pieces
from jigsolve.vision.cut_edge import (CutEdgeConfig, board_flood, changed_blobs, cut_edge_lines, grown_to_rims, mended,
                                     with_cut_edges)
from jigsolve.vision.pipeline import VisionConfig
from jigsolve.vision.contour import piece_boundary, signed_area
from jigsolve.vision.segment import segment


def _pieces(shape: tuple[int, int] = (360, 560)) -> np.ndarray:
    """Two piece-like shapes (a square with a round tab), labelled 1 and 2."""
    truth = np.zeros(shape, np.uint8)
    for k, x in enumerate((150, 400)):
        cv2.rectangle(truth, (x - 80, 100), (x + 80, 260), k + 1, -1)
        cv2.circle(truth, (x + 95, 180), 30, k + 1, -1)
    return truth


def _white_on_lid(truth: np.ndarray, rim: float = 10.0, seed: int = 0) -> np.ndarray:
    """White pieces on a white scanner lid: the piece 1 L darker than the lid, its cut edge a dark line
    ``rim`` L deep fading over 1.5 px inwards, sensor noise; an RGB scan."""
    rng = np.random.default_rng(seed)
    inside = cv2.distanceTransform((truth > 0).astype(np.uint8), cv2.DIST_L2, 3)
    light = np.where(truth > 0, 95.0 - rim * np.exp(-inside / 1.5), 96.0) + rng.normal(0, 0.6, truth.shape)
    lab = np.stack([light, np.zeros_like(light), np.zeros_like(light)], axis=-1).astype(np.float32)
    rgb = cv2.cvtColor(lab, cv2.COLOR_Lab2RGB)
    return np.clip(cv2.GaussianBlur(rgb, (0, 0), 0.8) * 255, 0, 255).astype(np.uint8)


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max(1, (a | b).sum()))


def _drawn_cut_edges(truth: np.ndarray, typical: float) -> tuple[np.ndarray, np.ndarray]:
    """The board's flood and the piece regions when every piece's cut edge is drawn as a line."""
    lines = cv2.morphologyEx((truth > 0).astype(np.uint8), cv2.MORPH_GRADIENT, np.ones((3, 3), np.uint8)) > 0
    board = board_flood(lines, typical)
    _, regions = cv2.connectedComponents((~board).astype(np.uint8), connectivity=4)
    return board, regions


def test_config_checks_its_values():
    with pytest.raises(ValueError, match="CutEdgeConfig.radius"):
        CutEdgeConfig(radius=0)
    with pytest.raises(ValueError, match="inside, agree, leak, near and whole"):
        CutEdgeConfig(leak=1.5)


def test_white_pieces_that_the_colour_finds_are_left_as_they_were():
    truth = _pieces()
    seg = segment(_white_on_lid(truth))
    assert with_cut_edges(seg) is seg


def test_lines_follow_the_cut_edge_not_the_noise():
    truth = _pieces()
    seg = segment(_white_on_lid(truth))
    lines = cut_edge_lines(seg.lab[..., 0], truth > 0)
    assert lines is not None
    edge = (truth > 0) & ~cv2.erode((truth > 0).astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    near = cv2.dilate(lines.astype(np.uint8), np.ones((7, 7), np.uint8)).astype(bool)
    far = cv2.dilate((truth > 0).astype(np.uint8), np.ones((21, 21), np.uint8)) == 0
    assert near[edge].mean() > 0.98         # the whole cut edge lies within 3 px of a line
    assert lines[far].mean() < 0.001        # the lid's own noise is no line


def test_without_a_cut_edge_nothing_is_added():
    # The same pieces with no darker edge: the lines are the noise alone and the cue must not invent pieces.
    truth = _pieces()
    seg = segment(_white_on_lid(truth, rim=0.0))
    assert with_cut_edges(seg).labels.max() <= max(2, seg.labels.max())


def test_a_leak_into_the_board_is_cut_off_and_a_missed_piece_added():
    truth = _pieces()
    typical = float((truth == 1).sum())
    board, regions = _drawn_cut_edges(truth, typical)
    colour = np.zeros_like(truth, np.int32)
    colour[truth == 1] = 1
    colour[0:120, 0:90] = 1                  # the first piece's blob leaked into the board, up to the border
    # the second piece: the colour found nothing of it
    out = mended(colour, regions, board, typical)
    first = out == out[180, 150]
    assert _iou(first, truth == 1) > 0.97
    second = out == out[180, 400]
    assert out[180, 400] > 0 and out[180, 400] != out[180, 150]
    assert _iou(second, truth == 2) > 0.97


def test_a_blob_a_little_inside_its_cut_edge_takes_the_edge_and_a_larger_one_is_left_as_it_was():
    # The colour 2 px inside the edge all round (pale print there): within a region of one piece's size the
    # cut edge is the piece's; a region over CutEdgeConfig.one typical blobs is left to the colour.
    truth = _pieces()
    board, regions = _drawn_cut_edges(truth, float((truth == 1).sum()))
    colour = truth.astype(np.int32)
    colour[cv2.erode(truth, np.ones((5, 5), np.uint8)) == 0] = 0   # the colour a little inside the edge
    out = mended(colour, regions, board, float((truth == 1).sum()))
    for k in (1, 2):
        assert _iou(out == out[180, 150 + 250 * (k - 1)], truth == k) > max(0.97, _iou(colour == k, truth == k))
    assert mended(colour, regions, board, float((truth == 1).sum()),
                  CutEdgeConfig(one=0.5)) is colour


def test_dark_boards_and_the_switch_leave_the_segmentation_alone():
    truth = _pieces()
    rgb = np.repeat(np.where(truth[..., None] > 0, 200, 20), 3, axis=2).astype(np.uint8)
    seg = segment(rgb)
    assert with_cut_edges(seg) is seg                       # a dark board: no darker edge can show
    lid = segment(_white_on_lid(truth))
    assert with_cut_edges(lid, CutEdgeConfig(enabled=False)) is lid


def test_a_generated_sheet_of_white_pieces_on_a_white_lid(tmp_path):
    synth = make_synth(SynthConfig(cut=CutConfig(3, 4), scan=ScanConfig(px=150, per_sheet=12, background="white"),
                                   seed=3))
    synth.write(tmp_path, workers=1)
    sources = collect_inputs([str(tmp_path)])[0]
    on = extract_pieces(sources, VisionConfig())
    off = extract_pieces(sources, VisionConfig(cut_edge=CutEdgeConfig(enabled=False)))
    assert len(on.solution.pieces) == 12
    assert len(off.solution.pieces) == 10      # the colour alone: two pieces lost to the lid's uneven light
    mended_blobs = on.solution.stats["vision"]["cut_edge_blobs"]
    assert list(mended_blobs) == [sources[0]] and mended_blobs[sources[0]] >= 2
    assert off.solution.stats["vision"]["cut_edge_blobs"] == {}


def test_changed_blobs_marks_what_gained_or_lost_pixels():
    before = np.zeros((10, 30), np.int32)
    before[2:8, 2:8], before[2:8, 12:18] = 1, 2
    after = before.copy()
    after[2:8, 22:28] = 3          # added
    after[2:4, 12:18] = 0          # blob 2 lost a part
    assert changed_blobs(before, after).tolist() == [False, False, True, True]



def test_a_pale_tab_beside_dark_print_keeps_its_edge():
    # Dark print (colour distance 70) on the left half, pale print (8) on the right: halfway to the piece's
    # median distance lies above the pale half, so its edge came 3 px in (the band); halfway to the print
    # just inside keeps it, as for the blobs the cut edges mend.
    rng = np.random.default_rng(1)
    blob = np.zeros((160, 200), bool)
    blob[50:110, 50:150] = True
    distance = np.where(blob, np.where(np.arange(200) < 100, 70.0, 8.0), 0.0) + rng.normal(0, 0.3, blob.shape)
    distance = cv2.GaussianBlur(distance.astype(np.float32), (0, 0), 1.0)
    for local, near in ((0.0, False), (3.0, True)):
        boundary = piece_boundary(distance, blob, local=local)
        right = boundary[boundary[:, 0] > 120]          # the pale half's top and bottom edges and its end
        off = np.minimum(np.abs(right[:, 1] - 49.5), np.abs(right[:, 1] - 109.5))
        off = np.minimum(off, np.abs(right[:, 0] - 149.5))
        assert (float(np.median(off)) < 1.0) == near


def test_a_piece_the_print_cut_in_two_is_joined_in_its_cut_edge():
    # The colour found the first piece as two halves, each half a piece (over the fragments' 0.3): the cut
    # edge's region is one piece's size, so the halves are one blob.
    truth = _pieces()
    typical = float((truth == 2).sum())
    board, regions = _drawn_cut_edges(truth, typical)
    colour = np.zeros_like(truth, np.int32)
    inner = cv2.erode(truth, np.ones((5, 5), np.uint8))
    colour[(inner == 1) & (np.arange(truth.shape[1]) < 145)] = 1
    colour[(inner == 1) & (np.arange(truth.shape[1]) > 155)] = 3
    colour[inner == 2] = 2
    out = mended(colour, regions, board, typical)
    assert out[180, 100] == out[180, 200] > 0
    assert _iou(out == out[180, 100], truth == 1) > 0.95
    assert out[180, 400] not in (0, out[180, 100])
    assert mended(colour, regions, board, typical, CutEdgeConfig(one=0.5)) is colour


def test_grey_print_beside_dark_print_on_a_lid_is_no_shadow():
    # Three fifths of the piece black, the rest grey (darker than the lid, of its hue, as a shadow is): its
    # median colour is the black, so it looked plain, and on a lid its grey half was cut off as shadow.
    blob = np.zeros((160, 200), bool)
    blob[50:110, 50:150] = True
    light = np.where(blob, np.where(np.arange(200) < 110, 5.0, 80.0), 97.0).astype(np.float32)
    lab = np.stack([light, np.zeros_like(light), np.zeros_like(light)], axis=-1)
    distance = np.abs(light - 97.0)
    boundary = piece_boundary(distance, blob, lab, on_lid=True)
    assert abs(signed_area(boundary)) > 0.9 * blob.sum()      # within the band (3 px) where the print is grey
    assert boundary[:, 0].max() > 145


def _on_black(truth: np.ndarray, dark: np.ndarray, seed: int = 0) -> np.ndarray:
    """Pieces on a black board, bright print but where ``dark`` (as black as the board), each cut edge the
    card's grey core fading over 1.5 px inwards (the generator's model), blur and sensor noise; RGB."""
    rng = np.random.default_rng(seed)
    inside = cv2.distanceTransform((truth > 0).astype(np.uint8), cv2.DIST_L2, 3)
    grey = np.where(truth > 0, np.where(dark, 8.0, 190.0), 8.0)
    grey = np.where(truth > 0, grey + (150.0 - grey) * 0.7 * np.exp(-inside / 1.5), grey)
    grey = cv2.GaussianBlur(grey.astype(np.float32), (0, 0), 0.7) + rng.normal(0, 4.5, truth.shape)
    return np.repeat(np.clip(grey, 0, 255).astype(np.uint8)[..., None], 3, axis=2)


def test_dark_print_on_a_black_board_is_found_by_its_cut_edge():
    truth = np.zeros((360, 1070), np.uint8)
    for k, x in enumerate((150, 400, 650, 900)):
        cv2.rectangle(truth, (x - 80, 100), (x + 80, 260), k + 1, -1)
        cv2.circle(truth, (x + 95, 180), 30, k + 1, -1)
    dark = truth == 4                                     # the last piece printed black all over,
    dark[100:261, 300:380] = True                         # the middle one's left half too
    seg = segment(_on_black(truth, dark))
    middle = seg.labels[180, 450]
    assert _iou(seg.labels == middle, truth == 2) < 0.7 and seg.labels[180, 900] == 0   # the colour misses them
    grown = grown_to_rims(seg)
    for x, k in ((450, 2), (900, 4)):
        assert _iou(grown.labels == grown.labels[180, x], truth == k) > 0.9    # to the line round it
        assert grown.mended[grown.labels[180, x]]
    assert grown.mended.sum() == 2
    for x in (150, 650):                                  # the whole pieces as they were
        np.testing.assert_array_equal(grown.labels == grown.labels[180, x], seg.labels == seg.labels[180, x])
    assert grown_to_rims(segment(_on_black(truth, np.zeros_like(dark)))).mended is None   # nothing to grow


def test_dark_print_the_rim_encloses_is_the_piece_s():
    # A band of black print across a piece (6 x 8 --similar on black, seed 0: the flag's fold cut a corner
    # piece into two blobs, neither taken) and a black patch by a flat side, the cut edge's light line round
    # both: what the colour missed touches no outer edge of the line's region, so the line test cannot see it
    truth = np.zeros((360, 570), np.uint8)
    for k, x in enumerate((150, 400)):
        cv2.rectangle(truth, (x - 80, 100), (x + 80, 260), k + 1, -1)
        cv2.circle(truth, (x + 95, 180), 30, k + 1, -1)
    dark = np.zeros(truth.shape, bool)
    dark[103:258, 130:160] = True                         # the band, short of the edges by the rim's width
    dark[103:140, 360:430] = True                         # the patch by the second piece's top side
    seg = segment(_on_black(truth, dark & (truth > 0)))
    assert seg.labels[180, 110] != seg.labels[180, 200]   # the colour cuts the first piece apart
    grown = grown_to_rims(seg)
    for x, y, k in ((110, 180, 1), (400, 200, 2)):
        assert _iou(grown.labels == grown.labels[y, x], truth == k) > 0.95
        assert grown.mended[grown.labels[y, x]]
    assert grown.labels[180, 110] == grown.labels[180, 200]


def test_a_tab_s_pale_tip_beyond_its_dark_neck_is_joined_to_its_piece():
    # A tab whose neck is printed as black as the board (8 x 13 --similar astronaut on black, seed 1): the colour
    # finds its tip as a blob of its own and the neck it misses is too thin to count, so the tab was cut off and
    # the piece read as an edge piece; with the tip, what the growth adds is thick
    truth = np.zeros((360, 600), np.uint8)
    for k, x in enumerate((150, 400)):
        cv2.rectangle(truth, (x - 80, 100), (x + 80, 260), k + 1, -1)
        cv2.rectangle(truth, (x + 80, 174), (x + 104, 185), k + 1, -1)     # the tab's neck, 12 px
        cv2.circle(truth, (x + 120, 180), 20, k + 1, -1)                  # its head
    dark = np.zeros(truth.shape, bool)
    dark[:, 228:257] = True                               # the first tab's neck and the head's near rim
    seg = segment(_on_black(truth, dark & (truth > 0)))
    body, tip = seg.labels[180, 150], seg.labels[180, 285]
    assert tip not in (0, body) and _iou(seg.labels == body, truth == 1) < 0.93
    grown = grown_to_rims(seg)
    assert grown.labels[180, 285] == grown.labels[180, 150] and grown.mended[grown.labels[180, 150]]
    assert _iou(grown.labels == grown.labels[180, 150], truth == 1) > 0.96
    np.testing.assert_array_equal(grown.labels == grown.labels[180, 400], seg.labels == seg.labels[180, 400])


def test_a_scan_of_mostly_dark_pieces_takes_a_piece_from_its_larger_blobs():
    # Two of three pieces printed black but for a strip: their blobs are the median one, a fifth of a piece
    # (the last sheet of a 10 x 10 on black held such pieces); regions of whole pieces are not taken for two
    truth = np.zeros((360, 820), np.uint8)
    for k, x in enumerate((150, 400, 650)):
        cv2.rectangle(truth, (x - 80, 100), (x + 80, 260), k + 1, -1)
        cv2.circle(truth, (x + 95, 180), 30, k + 1, -1)
    dark = np.zeros(truth.shape, bool)
    dark[:, 60:200] = dark[:, 310:450] = True
    seg = segment(_on_black(truth, dark & (truth > 0)))
    grown = grown_to_rims(seg)
    for x, k in ((215, 1), (465, 2)):
        assert _iou(seg.labels == seg.labels[180, x], truth == k) < 0.4
        assert _iou(grown.labels == grown.labels[180, x], truth == k) > 0.9


def test_the_board_texture_beside_a_real_piece_on_black_is_left_alone(shared_data):
    # toystory-back-48 1.png: specks of the black cloth beside a piece close a region there; without the rule
    # that the line round what a blob gains stands clearly above the board's texture, that piece grew a bump
    from jigsolve.vision import read_image

    seg = segment(read_image(str(shared_data / "toystory-back-48" / "1.png")))
    assert grown_to_rims(seg) is seg
    assert grown_to_rims(seg, CutEdgeConfig(rim_strength=0.0)) is not seg    # the rule is what keeps it
