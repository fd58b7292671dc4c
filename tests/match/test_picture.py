from dataclasses import replace

import numpy as np
import pytest

from jigsolve.match import MatchConfig, PictureConfig, all_pairs
from jigsolve.match.picture import colour_distance, picture_informative


def test_colour_distance_reads_the_blank_backwards_and_trims_the_ends():
    rng = np.random.default_rng(0)
    tabs = rng.uniform(0, 100, (3, 10, 3))
    blanks = rng.uniform(0, 100, (4, 10, 3))
    blanks[2] = tabs[1, ::-1]          # blank 2 continues tab 1 (they run opposite ways)
    blanks[2, 0] += 50                 # a corner sample off, trimmed away
    d = colour_distance(tabs, blanks, trim=0.1)
    assert d[1, 2] == pytest.approx(0.0, abs=1e-6)
    ref = np.sqrt(np.mean(np.sum((tabs[0, 1:9] - blanks[3, ::-1][1:9]) ** 2, axis=1)))
    assert d[0, 3] == pytest.approx(ref, rel=1e-9)
    assert colour_distance(tabs, blanks, trim=0.0)[1, 2] > 1.0


def test_picture_informative_compares_the_surest_matings_with_the_rest():
    rng = np.random.default_rng(1)
    n = 40                              # sides 0..19 tabs, 20..39 blanks; tab i's mate is blank 20 + i
    tab = np.repeat(np.arange(20), 20)
    blank = np.tile(np.arange(20, 40), 20)
    true = blank == tab + 20
    shape = np.where(true, 0.01, rng.uniform(0.05, 0.1, len(tab)))
    alike = np.where(true, 5.0, rng.uniform(30, 60, len(tab)))
    ok, info = picture_informative(shape, alike, tab, blank, n)
    assert ok and info["confident_matings"] == 20 and info["confident_colour_ratio"] < 0.2
    plain = rng.uniform(3, 4, len(tab))   # a plain card: mates no closer in colour than the rest
    ok, info = picture_informative(shape, plain, tab, blank, n)
    assert not ok and info["confident_colour_ratio"] > 0.8


def test_picture_config_is_checked():
    with pytest.raises(ValueError, match="picture mode"):
        PictureConfig(mode="sometimes")
    with pytest.raises(ValueError, match="weight"):
        PictureConfig(weight=-1)


def _synth_pieces(picture):
    from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
    from jigsolve.vision import VisionConfig, image_blobs, piece_from_blob

    synth = make_synth(SynthConfig(cut=CutConfig(5, 6), scan=ScanConfig(px=120, per_sheet=30, picture=picture),
                                   seed=3))
    rgb = synth.render_sheet(0)
    blobs, _ = image_blobs(rgb, "sheet.png", 0, VisionConfig())
    pieces = []
    for k, b in enumerate(blobs):
        try:
            pieces.append(piece_from_blob(b, k, VisionConfig()))
        except ValueError:
            pass
    return pieces


@pytest.mark.slow
def test_the_picture_cue_is_used_on_a_picture_and_not_on_a_plain_card():
    from jigsolve.assemble.sides import PairCost

    pieces = _synth_pieces("chelsea")
    assert all(s.colours is not None and len(s.colours) == len(s.points) for p in pieces for s in p.sides)
    both = all_pairs(pieces)
    assert both.picture["used"] and both.picture["confident_colour_ratio"] < 0.6
    shape = all_pairs(pieces, MatchConfig(picture=PictureConfig(mode="off")))
    assert shape.picture["used"] is False
    # the sides' best candidates agree more often: the colours separate mates the shapes confuse
    assert PairCost(pieces, both).mutual_fraction > PairCost(pieces, shape).mutual_fraction

    plain = _synth_pieces("plain")
    cand = all_pairs(plain)
    assert cand.picture["used"] is False and cand.picture["confident_colour_ratio"] > 0.6
    off = all_pairs(plain, MatchConfig(picture=PictureConfig(mode="off")))
    assert np.array_equal(cand.score, off.score)   # left out: the shape scores unchanged
    # pieces with no colours (not from scans): "on" says why it cannot
    bare = [replace(p, sides=tuple(replace(s, colours=None) for s in p.sides)) for p in plain]
    with pytest.raises(ValueError, match="carries no colours"):
        all_pairs(bare, MatchConfig(picture=PictureConfig(mode="on")))
    assert all_pairs(bare).picture["used"] is False


def test_pair_distance_is_the_matrix_distance_pair_by_pair():
    from jigsolve.match.picture import pair_colour_distance

    rng = np.random.default_rng(2)
    tabs, blanks = rng.uniform(0, 100, (5, 12, 3)), rng.uniform(0, 100, (5, 12, 3))
    np.testing.assert_allclose(pair_colour_distance(tabs, blanks), np.diag(colour_distance(tabs, blanks)))


def _strips(rng, sides, n=20, slope=None):
    """Strips (sides, n, 2, 3) at depths 4 and 8 px of a picture whose colour changes by ``slope`` per px
    towards the inside; the seam's other side continues it."""
    base = rng.uniform(20, 80, (sides, n, 3))
    slope = rng.uniform(-2, 2, (sides, 1, 3)) if slope is None else slope
    return np.stack([base + 4 * slope, base + 8 * slope], axis=2), base, slope


def test_gradient_compatibility_prefers_the_side_that_continues_the_gradient():
    from jigsolve.match.picture import gradient_compatibility

    rng = np.random.default_rng(4)
    tabs, base, slope = _strips(rng, 3)
    # blank 0 continues tab 1 across the seam: its colour keeps changing the same way, read backwards
    cont = base[1] - 4 * slope[1]                     # 4 px beyond the boundary, on the other piece
    blank0 = np.stack([cont, cont - 4 * slope[1]], axis=1)[::-1]
    jump = blank0 + np.array([15.0, 0, 0])             # the same, with a step of 15 L units at the seam
    blanks = np.stack([blank0, jump, _strips(rng, 1)[0][0]])
    d = gradient_compatibility(tabs, blanks, (4.0, 8.0), trim=0.0, eps=1.0)
    assert d.shape == (3, 3)
    assert int(np.argmin(d[1])) == 0 and int(np.argmin(d[:, 0])) == 1
    assert d[1, 0] < 0.05 * d[1, 1]                    # the step costs, the continued gradient does not
    # flat colours on both sides mate at no cost, the regularised covariance keeps it finite
    flat = np.full((1, 20, 2, 3), 50.0)
    assert gradient_compatibility(flat, flat, (4.0, 8.0), eps=10.0)[0, 0] == pytest.approx(0.0, abs=1e-9)


def test_evident_matings_count_clear_mutual_bests_only():
    from jigsolve.match.picture import evident_matings

    d = np.array([[1.0, 5.0, 6.0], [5.0, 1.0, 1.2], [6.0, 7.0, 1.1]])
    # 0-0 is clear; 1-1's row second (1.2) is too close; 2-2 is clear in its row, not in its column (1.2)
    assert evident_matings([d], 0.6) == 1
    assert evident_matings([d[:2], d[2:]], 0.6) == 1            # chunks of rows, the same count
    assert evident_matings([np.where(np.eye(3) > 0, 1.0, np.inf)], 0.6) == 0   # nothing to compare with
    assert evident_matings([], 0.6) == 0


@pytest.mark.parametrize("seed", range(6))
def test_the_best_two_of_row_blocks_are_those_of_the_whole_score(seed):
    """Read block by block (blocks of one row too), each row's and column's best and second best, and where
    the best lies, are those of the stacked score: ties (a coarse score) go to the first, as argmin's do."""
    from jigsolve.match.picture import best_two, evident_matings, mutual_fraction

    rng = np.random.default_rng(seed)
    d = rng.integers(0, 6, (23, 17)).astype(float)           # many ties
    d[rng.random(d.shape) < 0.3] = np.inf                     # pairs that cannot mate
    cuts = np.sort(rng.choice(np.arange(1, 23), 5, replace=False))
    blocks = np.split(d, cuts) + [d[:0]]
    b = best_two(iter(blocks))
    np.testing.assert_array_equal(b.row_best, np.argmin(d, axis=1))
    np.testing.assert_array_equal(b.col_best, np.argmin(d, axis=0))
    np.testing.assert_array_equal(b.row_two, np.partition(d, 1, axis=1)[:, :2])
    np.testing.assert_array_equal(b.col_two, np.partition(d, 1, axis=0)[:2])
    assert b.shape == d.shape
    row, col = np.argmin(d, axis=1), np.argmin(d, axis=0)
    mutual = (col[row] == np.arange(len(d))) & np.isfinite(d.min(axis=1))
    assert mutual_fraction(iter(blocks)) == mutual_fraction([d]) == mutual.sum() / 17
    assert evident_matings(iter(blocks), 0.6) == evident_matings([d], 0.6)


def test_a_template_cut_puzzle_is_solved_by_the_picture_alone(tmp_path):
    """Every piece of one shape: the shapes cannot tell mates apart, the colours do, and say so themselves."""
    from jigsolve.assemble import AssemblyConfig, assemble
    from jigsolve.score import score
    from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
    from jigsolve.vision import collect_inputs, extract_pieces

    synth = make_synth(SynthConfig(cut=CutConfig(4, 5, template=True),
                                   scan=ScanConfig(px=120, per_sheet=20, picture="astronaut", background="green"),
                                   seed=2))
    synth.write(tmp_path)
    pieces = list(extract_pieces(collect_inputs([str(tmp_path)])[0]).solution.pieces)
    assert len(pieces) == 20
    shape = all_pairs(pieces, MatchConfig(picture=PictureConfig(mode="off")))
    assert PairCost_fraction(pieces, shape) < 0.5           # the shapes alone: most best mates not mutual
    cand = all_pairs(pieces)
    assert cand.picture["used"] and cand.picture["gradient"]
    assert cand.picture["evident_matings"] >= 8
    asm = assemble(pieces, AssemblyConfig())
    assert asm.complete and score(asm.solution, synth.truth, truth_dir=tmp_path).perfect


def PairCost_fraction(pieces, cand) -> float:
    from jigsolve.assemble.sides import PairCost

    return PairCost(pieces, cand).mutual_fraction


def test_the_picture_weight_is_raised_only_when_it_mates_more_sides():
    from jigsolve.match.candidates import _weight_step
    from jigsolve.match.picture import mutual_fraction

    rng = np.random.default_rng(5)
    n = 30
    noise_shape = rng.uniform(0.0, 3.0, (n, n))                  # shapes that tell nothing
    colour = rng.uniform(0.6, 1.4, (n, n))
    colour[np.arange(n), rng.permutation(n)] = 0.2               # the colours know every mate
    results = [(0, noise_shape[:15], None), (15, noise_shape[15:], None)]
    chunks = [colour[:15], colour[15:]]
    assert mutual_fraction(chunks) == 1.0
    step, frac = _weight_step(results, chunks, 1.0, PictureConfig())
    assert step > 1.0 and frac[f"{step:g}"] > frac["1"] + 0.03
    # shapes that know every mate: the weight stays
    good_shape = noise_shape.copy()
    good_shape[np.arange(n), np.argmin(colour, axis=1)] = 0.01
    results = [(0, good_shape[:15], None), (15, good_shape[15:], None)]
    assert _weight_step(results, chunks, 1.0, PictureConfig())[0] == 1.0
    assert _weight_step(results, chunks, 1.0, PictureConfig(weight_steps=(1.0,)))[0] == 1.0
    with pytest.raises(ValueError, match="weight_steps"):
        PictureConfig(weight_steps=())


def test_the_gate_opens_when_the_colours_add_mutual_best_matings():
    from jigsolve.match.candidates import _adds_mutual

    rng = np.random.default_rng(7)
    n = 30
    mates = rng.permutation(n)
    shape = rng.uniform(0.5, 1.5, (n, n))
    shape[np.arange(15), mates[:15]] = 0.1                       # the shapes know half the mates
    colour = rng.uniform(0.6, 1.4, (n, n))
    colour[np.arange(n), mates] = 0.3                            # the colours agree, and know the rest too
    results = [(0, shape[:15], None), (15, shape[15:], None)]
    info: dict = {}
    assert _adds_mutual(results, [colour[:15], colour[15:]], 1.0, PictureConfig(), info)
    assert info["mutual_with_colour"] >= info["mutual_shapes_alone"] + 0.1
    noise = rng.uniform(0.6, 1.4, (n, n))                        # a plain card's colours: noise
    info = {}
    assert not _adds_mutual(results, [noise[:15], noise[15:]], 1.0, PictureConfig(), info)
    assert info["mutual_with_colour"] < info["mutual_shapes_alone"]
    with pytest.raises(ValueError, match="added_mutual"):
        PictureConfig(added_mutual=0)


@pytest.mark.parametrize("seed", range(4))
def test_the_median_of_blocks_is_numpys_median_of_them_joined(seed):
    from jigsolve.match.picture import median_of

    rng = np.random.default_rng(seed)
    for _ in range(50):
        blocks = [rng.normal(size=rng.integers(0, 40)) if rng.random() < 0.5
                  else rng.integers(0, 4, rng.integers(0, 30)).astype(float) for _ in range(rng.integers(1, 6))]
        joined = np.concatenate(blocks)
        if len(joined):   # even and odd counts, ties, one value repeated, a bin of one
            assert median_of(lambda b=blocks: iter(b), bits=int(rng.integers(1, 24))) == float(np.median(joined))
    assert np.isnan(median_of(lambda: iter([np.zeros(0)])))


@pytest.mark.slow
def test_a_colour_term_computed_again_is_the_term_held():
    """Large colour terms are computed again for each pass rather than held: the same candidates, exactly."""
    pieces = _synth_pieces("chelsea")
    held = all_pairs(pieces)
    again = all_pairs(pieces, MatchConfig(picture=PictureConfig(hold_term_mb=0.0)))
    assert held.picture["used"] and held.picture == again.picture
    for name in ("tab", "blank", "score", "shift", "rotation", "translation"):
        np.testing.assert_array_equal(getattr(held, name), getattr(again, name))


def _two_depth_case(rng, signal_at: tuple[int, ...], n_sides: int = 15, n: int = 24):
    """Tabs 0..14 and blanks 15..29 (each tab's mate one blank, the blank's colours read backwards), strips
    at 4, 8 and 16 px whose colours match across a mating at depths ``signal_at`` (the rest noise)."""
    from types import SimpleNamespace

    mates = rng.permutation(n_sides)
    strips = rng.uniform(0, 100, (2 * n_sides, n, 3, 3)).astype(np.float32)
    for d in signal_at:
        profile = rng.uniform(0, 100, (n_sides, n, 3)).astype(np.float32)
        strips[:n_sides, :, d] = profile
        strips[n_sides + mates, :, d] = profile[:, ::-1]
    cand = SimpleNamespace(tab_ids=np.arange(n_sides), blank_ids=np.arange(n_sides, 2 * n_sides))
    shape = rng.uniform(0.5, 1.5, (n_sides, n_sides))            # shapes that tell nothing
    return cand, strips, [(0, shape, None)], mates


@pytest.mark.parametrize("seed", range(3))
def test_the_colours_are_read_deeper_when_that_mates_more_sides(seed):
    from jigsolve.match.candidates import _deeper_if_surer, _picture_scores
    from jigsolve.match.picture import median_of

    pc = PictureConfig()
    for signal_at, deeper in (((1, 2), True), ((0, 1), False)):
        cand, strips, results, mates = _two_depth_case(np.random.default_rng(seed), signal_at)
        colours = strips[:, :, :2].mean(axis=2)                 # as sampled: 4 and 8 px in
        near, _ = _picture_scores(cand, colours, strips, pc.strip_depths_px, results, pc)
        unit = median_of(lambda t=near: (c.ravel() for c in t))
        info: dict = {}
        term, _ = _deeper_if_surer(cand, (near, unit, 1.0), strips, results, pc, info)
        assert (info["colour_depths_px"] == [8.0, 16.0]) is deeper
        assert (info["mutual_by_depth"]["deep"] > info["mutual_by_depth"]["near"]) is deeper
        best = np.argmin(term[0], axis=1)
        assert np.mean(best == mates) == 1.0                   # the term kept knows every mate
        off: dict = {}
        assert _deeper_if_surer(cand, (near, unit, 1.0), None, results, pc, off)[0] is near and not off
    with pytest.raises(ValueError, match="picture deep"):
        PictureConfig(deep="sometimes")
