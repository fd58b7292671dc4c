import cv2
import numpy as np
import pytest

from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
from jigsolve.synth.scan import parse_colour
from jigsolve.vision.segment import estimate_background, segment, to_lab


@pytest.mark.parametrize("background", ["black", "lightgreen", "pink", "lightblue", "darkgrey"])
def test_finds_every_piece_on_any_background(background):
    synth = make_synth(SynthConfig(cut=CutConfig(3, 3), scan=ScanConfig(px=90, per_sheet=9, background=background),
                                   seed=2))
    img = synth.render_sheet(0)
    seg = segment(img)
    assert seg.labels.max() == 9
    want = to_lab(np.array([[parse_colour(background)]], np.uint8))[0, 0]
    assert np.linalg.norm(estimate_background(to_lab(img)) - want) < 5


def _sheet(h=300, w=400, bg=(20, 20, 20), fg=(230, 230, 225)):
    img = np.zeros((h, w, 3), np.uint8)
    img[:] = bg
    return img, fg


def test_fills_small_holes_keeps_large_ones_and_drops_dust():
    img, fg = _sheet()
    cv2.rectangle(img, (40, 40), (180, 180), fg, -1)
    cv2.putText(img, "37", (80, 120), cv2.FONT_HERSHEY_SIMPLEX, 1.0, (30, 30, 120), 2)  # a handwritten number
    cv2.rectangle(img, (220, 40), (360, 180), fg, -1)
    cv2.rectangle(img, (250, 70), (330, 150), (20, 20, 20), -1)  # a large hole (a closed-off blank)
    cv2.circle(img, (200, 260), 3, fg, -1)  # dust
    seg = segment(img)
    assert seg.labels.max() == 2 and seg.specks == 1
    assert seg.labels[100, 100] > 0          # the number is filled in
    assert seg.labels[110, 290] == 0         # the large hole stays open


def test_separates_pieces_touching_by_a_thin_bridge():
    img, fg = _sheet()
    cv2.rectangle(img, (40, 60), (180, 200), fg, -1)
    cv2.rectangle(img, (187, 60), (320, 200), fg, -1)
    cv2.rectangle(img, (180, 129), (187, 131), fg, -1)  # the pieces touch over 3 px
    assert segment(img).labels.max() == 2


def test_rejects_non_rgb():
    with pytest.raises(ValueError, match="RGB"):
        segment(np.zeros((10, 10), np.uint8))


def test_boundary_of_a_plain_piece_is_not_cut_by_dark_print_at_its_edge():
    # toystory-48: a mostly tan piece whose tab carries dark brown print, on a black background.
    # The boundary must stay within the 3 px band round the blob there, not follow the print
    # (which took it 30 px in).  Inside the band it still sits up to 3 px in: a known limit.
    from jigsolve.vision.contour import piece_boundary
    rgb = np.zeros((200, 200, 3), np.uint8)
    rgb[50:150, 50:150] = (200, 170, 110)                # plain tan piece, 100 x 100 px
    rgb[50:150, 50:80] = (60, 35, 20)                    # dark print along its left edge
    rgb = cv2.GaussianBlur(rgb, (0, 0), 1.0)
    seg = segment(rgb)
    blob = seg.labels == seg.labels[100, 100]
    b = piece_boundary(seg.distance, blob, seg.lab)
    left = b[(b[:, 1] > 60) & (b[:, 1] < 140) & (b[:, 0] < 100)]
    assert len(left) and np.abs(left[:, 0] - 49.5).max() < 4.0, left[:, 0].max()


def test_hysteresis_mask_equals_scikit_image():
    from skimage.filters import apply_hysteresis_threshold

    from jigsolve.vision.segment import hysteresis_mask

    img = cv2.GaussianBlur(np.random.default_rng(0).uniform(0, 1, (300, 400)).astype(np.float32), (0, 0), 3)
    for low, high in [(0.45, 0.55), (0.48, 0.52), (0.5, 0.5)]:
        np.testing.assert_array_equal(hysteresis_mask(img, low, high), apply_hysteresis_threshold(img, low, high))


def test_colour_distance_and_holes_equal_the_numpy_and_scipy_references():
    from scipy import ndimage as ndi

    from jigsolve.vision.segment import colour_distance, fill_small_holes

    rng = np.random.default_rng(1)
    lab = rng.uniform(-60, 100, (120, 90, 3)).astype(np.float32)
    for background in (lab[5, 7], cv2.GaussianBlur(lab, (0, 0), 4)):   # one colour, a field
        ref = np.linalg.norm(lab.astype(np.float64) - background, axis=2)
        np.testing.assert_allclose(colour_distance(lab, background), ref, rtol=1e-5, atol=1e-4)
    assert colour_distance(lab.astype(np.float64), lab[0, 0]).dtype == np.float32
    # holes as scipy's binary_fill_holes finds them (4-connected background), all small enough to fill
    mask = cv2.GaussianBlur(rng.uniform(0, 1, (200, 260)).astype(np.float32), (0, 0), 2) > 0.5
    assert (ndi.binary_fill_holes(mask) & ~mask).sum() > 100
    np.testing.assert_array_equal(fill_small_holes(mask, 1e9), ndi.binary_fill_holes(mask))


def test_otsu_threshold_equals_scikit_image():
    from skimage.filters import threshold_otsu

    from jigsolve.vision.segment import otsu_threshold

    rng = np.random.default_rng(3)
    two_modes = np.r_[rng.normal(5, 2, 40000), rng.normal(40, 6, 9000)].reshape(140, 350).astype(np.float32)
    for img in (two_modes, rng.uniform(0, 1, (64, 80)).astype(np.float32), two_modes[::3, ::2],
                np.full((10, 10), 2.5, np.float32)):
        assert otsu_threshold(img) == float(threshold_otsu(img))


def test_touching_pieces_split_as_when_every_radius_measured_its_parts(monkeypatch):
    # The parts of each erosion are counted first and measured only when there are two or more; told there
    # are always many, split_touching measures them at every radius, as it was first written.
    from jigsolve.vision.segment import split_touching
    rng = np.random.default_rng(5)
    labels = np.zeros((400, 600), np.int32)
    for k in range(12):   # pairs of squares joined by bridges 1-15 px wide, some with a nub
        y, x = 20 + 120 * (k // 4), 10 + 150 * (k % 4)
        labels[y:y + 60, x:x + 55] = k + 1
        labels[y:y + 60, x + 70:x + 125] = k + 1
        w = int(rng.integers(1, 16))
        labels[y + 30 - w // 2:y + 30 + (w + 1) // 2, x + 55:x + 70] = k + 1
        if k % 3 == 0:
            labels[y + 60:y + 66, x + 20:x + 26] = k + 1   # a nub that one erosion cuts off, too small to split
    counted = {m: split_touching(labels, 6, m) for m in (0.0, 0.2)}
    assert 12 < counted[0.2].max() < 24   # some pairs were split, some were not
    monkeypatch.setattr(cv2, "connectedComponents", lambda image, connectivity: (99, None))
    for m, got in counted.items():
        np.testing.assert_array_equal(got, split_touching(labels, 6, m))


@pytest.mark.parametrize("radius", [1, 2, 3, 5, 8, 13, 20, 27, 40])
def test_eroding_by_the_disks_rectangles_is_eroding_by_the_disk(radius):
    from jigsolve.vision.segment import disk, erode_disk
    rng = np.random.default_rng(radius)
    blobs = (cv2.GaussianBlur(rng.random((150, 170)).astype(np.float32), (0, 0), 6) > 0.5).astype(np.uint8)
    blobs[:, :30] = 1                                  # a blob running off the image's edge
    grey = rng.integers(0, 256, (90, 60)).astype(np.uint8)
    for image in (blobs, blobs * 255, grey):
        np.testing.assert_array_equal(erode_disk(image, radius), cv2.erode(image, disk(radius)))
