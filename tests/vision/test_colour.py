import numpy as np
import pytest

from jigsolve.vision.colour import boundary_colours, boundary_normals, rgb_to_lab, side_colours


def _square(x0, y0, x1, y1, n=40):
    t = np.linspace(0, 1, n, endpoint=False)
    return np.vstack([np.c_[x0 + (x1 - x0) * t, np.full(n, y0)], np.c_[np.full(n, x1), y0 + (y1 - y0) * t],
                      np.c_[x1 - (x1 - x0) * t, np.full(n, y1)], np.c_[np.full(n, x0), y1 - (y1 - y0) * t]])


@pytest.mark.parametrize("reverse", [False, True])
def test_normals_point_inside_either_way_round(reverse):
    b = _square(10, 10, 90, 90)
    b = b[::-1] if reverse else b
    n = boundary_normals(b)
    centre = np.array([50.0, 50.0])
    # every normal points towards the inside (away from the side it sits on)
    assert (((centre - b) * n).sum(axis=1) > 0).all()


def test_colours_are_read_inside_the_piece_not_outside():
    # a red square piece on a blue background
    rgb = np.zeros((100, 100, 3), np.uint8)
    rgb[:] = (0, 0, 255)
    rgb[20:80, 20:80] = (255, 0, 0)
    b = _square(20, 20, 80, 80)
    lab = boundary_colours(rgb, b)
    red = rgb_to_lab(np.array([255, 0, 0]))
    assert np.allclose(lab[5:35], red, atol=1.0)   # away from the corners, the strip is all red
    # each side sample takes its nearest boundary point's colour
    (side,) = side_colours(b, lab, [np.c_[np.linspace(30, 70, 9), np.full(9, 20.2)]])
    assert side.shape == (9, 3) and np.allclose(side, red, atol=1.0)


def test_pieces_from_scans_carry_side_colours(small_synth):
    from jigsolve.vision import VisionConfig, image_blobs, piece_from_blob

    rgb = small_synth.render_sheet(0)
    blobs, _ = image_blobs(rgb, "sheet", 0, VisionConfig())
    piece = piece_from_blob(blobs[0], 0, VisionConfig())
    for s in piece.sides:
        assert s.colours.shape == (len(s.points), 3)
        assert 60 < float(np.median(s.colours[:, 0])) <= 100     # a plain white card: light
