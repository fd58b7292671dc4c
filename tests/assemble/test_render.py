"""solution.png shows the picture: the truth's placements rendered from the scans give back the printed picture."""

import numpy as np
from skimage.transform import resize

from jigsolve.assemble import render_assembled
from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
from jigsolve.synth.scan import load_picture, picture_map
from jigsolve.vision import read_image


def _grey(img, shape=(30, 40)):
    g = resize(np.asarray(img, float).mean(axis=2), shape, anti_aliasing=True)
    return (g - g.mean()) / (g.std() + 1e-9)


def test_the_rendered_puzzle_is_the_printed_picture(tmp_path):
    rows, cols, px = 3, 4, 100
    synth = make_synth(SynthConfig(cut=CutConfig(rows, cols), scan=ScanConfig(px=px, per_sheet=6, picture="chelsea",
                                                                              noise=0.3), seed=2))
    synth.write(tmp_path)
    truth = synth.truth
    images = {p.source: read_image(str(tmp_path / p.source)) for p in truth.pieces}
    pic = render_assembled(truth.piece_by_id(), list(truth.puzzles[0].placements), images, rows, cols, px)
    # The canvas spans the outlines, tabs included (5 % of a cell beyond them): cut it to the grid.
    pad = (np.array(pic.shape[:2]) - (rows * px, cols * px)) // 2
    grid = pic[pad[0]:pad[0] + rows * px, pad[1]:pad[1] + cols * px]
    picture = load_picture("chelsea")
    m = picture_map(picture.shape, cols * px, rows * px)
    x0, y0, s = m[0, 2], m[1, 2], m[0, 0]
    printed = picture[int(y0):int(y0 + s * rows * px), int(x0):int(x0 + s * cols * px)]
    a, b = _grey(grid), _grey(printed)
    assert float((a * b).mean()) > 0.8                       # the same picture
    assert float((a * np.roll(b, 10, axis=1)).mean()) < 0.8  # and a shifted one is not
