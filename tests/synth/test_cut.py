import numpy as np
import pytest
from shapely.geometry import Polygon
from shapely.ops import unary_union

from jigsolve.synth.cut import Cut, CutConfig


def _cut(rows=5, cols=6, seed=1, **kw):
    return Cut(CutConfig(rows=rows, cols=cols, **kw), np.random.default_rng(seed))


def test_kind_counts_follow_the_grid():
    cut = _cut(5, 6)
    flats = [cut.side_kinds(r, c).count("flat") for r, c in cut.cells]
    assert flats.count(2) == 4
    assert flats.count(1) == 2 * (5 - 2) + 2 * (6 - 2)
    assert flats.count(0) == (5 - 2) * (6 - 2)


def test_pieces_tile_the_rectangle_without_overlap():
    cut = _cut(4, 5)
    polys = [Polygon(cut.piece_outline(r, c, 300)) for r, c in cut.cells]
    assert all(p.is_valid for p in polys)
    assert sum(p.area for p in polys) == pytest.approx(20.0, rel=1e-3)
    assert unary_union(polys).area == pytest.approx(20.0, rel=1e-3)


def test_mating_sides_are_one_curve_tab_against_blank():
    cut = _cut(3, 4)
    for r, c in cut.cells:
        sides = cut.piece_sides(r, c)
        kinds = cut.side_kinds(r, c)
        if c + 1 < 4:  # right side of (r, c) mates the left side of (r, c + 1)
            other = cut.piece_sides(r, c + 1)[0]
            np.testing.assert_allclose(sides[2], other[::-1])
            assert {kinds[2], cut.side_kinds(r, c + 1)[0]} == {"tab", "blank"}
        if r + 1 < 3:  # bottom of (r, c) mates the top of (r + 1, c)
            other = cut.piece_sides(r + 1, c)[3]
            np.testing.assert_allclose(sides[1], other[::-1])
            assert {kinds[1], cut.side_kinds(r + 1, c)[3]} == {"tab", "blank"}


def test_frame_is_straight_and_inner_sides_are_not():
    cut = _cut(3, 3)
    top = cut.side_curve(("h", 0, 1))
    assert np.ptp(top[:, 1]) == 0.0
    left = cut.side_curve(("v", 1, 0))
    assert np.ptp(left[:, 0]) == 0.0
    inner = cut.side_curve(("h", 1, 1))
    assert np.ptp(inner[:, 1]) > 0.2  # a tab or a blank sticks out


def test_reproducible_and_seed_dependent():
    a, b, c = _cut(seed=3), _cut(seed=3), _cut(seed=4)
    np.testing.assert_array_equal(a.piece_outline(2, 2), b.piece_outline(2, 2))
    assert not np.allclose(a.piece_outline(2, 2), c.piece_outline(2, 2))


def test_similar_makes_tabs_nearly_identical():
    def spread(cut):
        radii = np.array([t.radius for t in cut.h_tabs.values()])
        return radii.std()
    normal, similar = _cut(8, 8), _cut(8, 8, similar=True)
    assert spread(similar) < 0.15 * spread(normal)
    # no two sides alike by default: their shapes differ by more than the similar spread
    assert np.ptp(np.array([t.center for t in normal.h_tabs.values()])) > 0.1


def test_bad_grid_raises():
    with pytest.raises(ValueError, match="rows and cols"):
        CutConfig(rows=0, cols=4)
    with pytest.raises(ValueError, match="at least 2 pieces"):
        CutConfig(rows=1, cols=1)


def test_a_template_cut_gives_every_interior_piece_one_of_two_shapes():
    cut = _cut(5, 6, template=True)
    assert np.allclose(cut.grid[..., 0], np.arange(7)[None, :]) and np.allclose(cut.grid[..., 1], np.arange(6)[:, None])
    shapes = {}
    for r in range(1, 4):
        for c in range(1, 5):
            o = cut.piece_outline(r, c, 200) - (c, r)      # the cell's own frame
            key = tuple(cut.side_kinds(r, c))
            shapes.setdefault(key, []).append(o)
    assert len(shapes) == 2                                 # tabs left/right and blanks up/down, or the reverse
    for outlines in shapes.values():
        assert all(np.allclose(o, outlines[0], atol=1e-9) for o in outlines)
    assert all(Polygon(cut.piece_outline(r, c, 200)).is_valid for r, c in cut.cells)
    # a random cut: no two interior pieces alike
    free = _cut(5, 6)
    assert not np.allclose(free.piece_outline(1, 1, 200) - (1, 1), free.piece_outline(3, 3, 200) - (3, 3), atol=1e-3)
