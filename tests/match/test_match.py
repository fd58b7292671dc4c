import numpy as np
import pytest
from scipy.optimize import minimize

from jigsolve.match import MatchConfig, all_pairs, procrustes_2d, side_score
from jigsolve.model import Piece, Side


def _curve(n=40, seed=0):
    rng = np.random.default_rng(seed)
    x = np.linspace(0, 100, n)
    y = 15 * np.sin(x / 100 * np.pi) * rng.uniform(0.5, 1.5) + rng.normal(0, 0.3, n).cumsum()
    return np.stack([x, y], axis=1)


def _move(p, theta, t):
    c, s = np.cos(theta), np.sin(theta)
    return p @ np.array([[c, -s], [s, c]]).T + t


def _brute_force(u, v, slack=0):
    """Numerical optimum of sum |E u_j - v'_(j+d)|^2 over shifts and (theta, tx, ty)."""
    v_rev = v[::-1]
    core = u[slack: len(u) - slack]
    best = np.inf
    for d in range(len(v_rev) - len(core) + 1):
        w = v_rev[d: d + len(core)]
        f = lambda x, w=w: ((_move(core, x[0], x[1:]) - w) ** 2).sum()
        for th0 in np.linspace(-np.pi, np.pi, 8, endpoint=False):
            res = minimize(f, [th0, 0, 0], method="BFGS")
            best = min(best, res.fun)
    return best


def test_procrustes_recovers_a_rigid_motion():
    p = _curve()
    q = _move(p, 0.7, np.array([5.0, -3.0]))
    rss, theta, t = procrustes_2d(p, q)
    assert rss == pytest.approx(0.0, abs=1e-9)
    assert theta == pytest.approx(0.7)
    np.testing.assert_allclose(_move(p, theta, t), q, atol=1e-9)


@pytest.mark.parametrize("slack", [0, 3])
def test_closed_form_equals_brute_force(slack):
    rng = np.random.default_rng(2)
    u = _curve(30, 1)
    v = _move(u[::-1], -1.2, np.array([40.0, 10.0])) + rng.normal(0, 0.8, u.shape)
    v = np.vstack([v, v[-1] + [[1.0, 0.5], [2.0, 1.0]]])  # v longer than u: shifts are tried
    got = side_score(u, v, slack=slack)
    n = len(u) - 2 * slack
    assert got.rms_px ** 2 * n == pytest.approx(_brute_force(u, v, slack), rel=1e-6, abs=1e-6)


def test_a_mating_side_scores_near_zero_and_maps_onto_its_mate():
    u = _curve(50, 3)
    v = _move(u, 2.0, np.array([-7.0, 12.0]))[::-1]  # the mate runs the other way
    r = side_score(u, v)
    assert r.score < 1e-9 and r.shift == 0
    np.testing.assert_allclose(_move(u, r.rotation, np.array(r.translation)), v[::-1], atol=1e-6)
    other = side_score(u, _curve(50, 9)[::-1])
    assert other.score > 100 * max(r.score, 1e-12)


def test_scores_compare_across_resolutions():
    u = _curve(40, 4)
    v = _move(u, 0.3, np.array([1.0, 2.0]))[::-1] + np.random.default_rng(0).normal(0, 0.5, u.shape)
    a, b = side_score(u, v), side_score(2 * u, 2 * v)
    assert a.score == pytest.approx(b.score, rel=1e-9)
    assert b.rms_px == pytest.approx(2 * a.rms_px)


def test_bad_sides_name_the_piece_and_side():
    with pytest.raises(ValueError, match="piece 7 side 2.*NaN"):
        side_score(np.array([[0, 0], [1, np.nan], [2, 0], [3, 0], [4, 0]]), _curve(), name_u="piece 7 side 2")
    with pytest.raises(ValueError, match="piece 3 side 1: side has 2 points"):
        side_score(np.zeros((2, 2)), _curve(), name_u="piece 3 side 1")


def _pieces_from_truth(synth, pieces_px=100):
    """Pieces whose sides are the exact cut (front view), for the all-pairs structure's tests."""
    from jigsolve.vision.contour import resample_open

    cut = synth.cuts[0]
    out = []
    for pid, (r, c) in enumerate(cut.cells):
        sides = cut.piece_sides(r, c, 400)
        kinds = cut.side_kinds(r, c)
        centroid = cut.piece_corners(r, c).mean(axis=0) * pieces_px
        rng = np.random.default_rng(pid)
        theta = rng.uniform(0, 2 * np.pi)
        sd = []
        for s, k in zip(sides, kinds):
            pts = resample_open(s * pieces_px, 32) - centroid
            sd.append(Side(k, points=_move(pts, theta, np.zeros(2)), arclength=1.0))
        out.append(Piece(id=pid, source="x.png", centroid=(0, 0), corners=np.zeros((4, 2)), sides=tuple(sd)))
    return out


@pytest.fixture(scope="module")
def truth_pieces():
    from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth

    synth = make_synth(SynthConfig(cut=CutConfig(5, 6), scan=ScanConfig(px=100), seed=4))
    return synth, _pieces_from_truth(synth)


def _true_mates(synth):
    cut = synth.cuts[0]
    ids = {cell: i for i, cell in enumerate(cut.cells)}
    mates = []
    for (r, c), i in ids.items():
        if (r, c + 1) in ids:
            mates.append(((i, 2), (ids[(r, c + 1)], 0)))
        if (r + 1, c) in ids:
            mates.append(((i, 1), (ids[(r + 1, c)], 3)))
    return mates


def test_all_pairs_ranks_every_true_mate_first(truth_pieces):
    synth, pieces = truth_pieces
    cand = all_pairs(pieces, MatchConfig(slack=0))
    t = cand.table
    index = {(int(p), int(s)): i for i, (p, s) in enumerate(zip(t.piece, t.side))}
    for a, b in _true_mates(synth):
        i, j = index[a], index[b]
        best = cand.for_side(i)[0][0]
        assert best == j, (a, b)
    assert cand.pairs_scored <= cand.pairs_total
    # the dense matrix agrees with the per-pair reference
    ti, bi = np.flatnonzero(t.is_tab)[3], np.flatnonzero(~t.is_tab)[5]
    row, col = np.searchsorted(cand.tab_ids, ti), np.searchsorted(cand.blank_ids, bi)
    if np.isfinite(cand.dense[row, col]):
        ref = side_score(t.points[ti], t.points[bi])
        assert cand.dense[row, col] == pytest.approx(ref.score, rel=1e-6)


def test_kept_motions_put_a_tab_onto_its_blank(truth_pieces):
    synth, pieces = truth_pieces
    cand = all_pairs(pieces, MatchConfig(slack=2))
    t = cand.table
    for k in range(0, len(cand.tab), 7):
        a, b = cand.tab[k], cand.blank[k]
        ref = side_score(t.points[a], t.points[b], slack=2)
        assert cand.score[k] == pytest.approx(ref.score, rel=1e-6, abs=1e-7)
        assert cand.rotation[k] == pytest.approx(ref.rotation, abs=1e-6)
        np.testing.assert_allclose(cand.translation[k], ref.translation, atol=1e-6)


def test_workers_and_top_k(truth_pieces):
    _, pieces = truth_pieces
    one = all_pairs(pieces, MatchConfig(top_k=3, chunk=7), workers=1)
    two = all_pairs(pieces, MatchConfig(top_k=3, chunk=7), workers=2)
    np.testing.assert_array_equal(one.tab, two.tab)
    np.testing.assert_array_equal(one.score, two.score)
    # every side keeps its own 3 best (from the dense matrix), and the structure holds little else
    kept = set(zip(one.tab.tolist(), one.blank.tolist()))
    for r, row in enumerate(one.dense):
        for c in np.argsort(row)[:3]:
            if np.isfinite(row[c]):
                assert (int(one.tab_ids[r]), int(one.blank_ids[c])) in kept
    for c, col in enumerate(one.dense.T):
        for r in np.argsort(col)[:3]:
            if np.isfinite(col[r]):
                assert (int(one.tab_ids[r]), int(one.blank_ids[c])) in kept
    assert len(kept) <= 3 * len(one.table)


@pytest.mark.slow
def test_dask_cluster_gives_the_local_result(truth_pieces):
    distributed = pytest.importorskip("distributed")
    _, pieces = truth_pieces
    local = all_pairs(pieces, MatchConfig(chunk=9))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            remote = all_pairs(pieces, MatchConfig(chunk=9), dask_address=client)
    np.testing.assert_array_equal(local.tab, remote.tab)
    np.testing.assert_array_equal(local.blank, remote.blank)
    np.testing.assert_allclose(local.score, remote.score)


def test_a_bad_side_names_its_piece(truth_pieces):
    _, pieces = truth_pieces
    p = pieces[7]
    k = next(i for i, s in enumerate(p.sides) if s.kind != "flat")
    pts = p.sides[k].points.copy()
    pts[3, 1] = np.nan
    sides = list(p.sides)
    sides[k] = Side(p.sides[k].kind, points=pts)
    from dataclasses import replace
    bad = pieces[:7] + [replace(p, sides=tuple(sides))] + pieces[8:]
    with pytest.raises(ValueError, match=f"piece {p.id} side {k}: side points contain NaN"):
        all_pairs(bad)


def test_prefilters_keep_every_true_mate_of_scanned_pieces(tmp_path):
    """On simulated scans at default noise, through the vision stage, no true mate is filtered out."""
    from jigsolve.match import compatible
    from jigsolve.match.candidates import SideTable
    from jigsolve.model import Solution
    from jigsolve.score import match_pieces
    from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
    from jigsolve.vision import collect_inputs, extract_pieces

    synth = make_synth(SynthConfig(cut=CutConfig(4, 5), scan=ScanConfig(px=160, per_sheet=20), seed=21))
    synth.write(tmp_path)
    pieces = list(extract_pieces(collect_inputs([str(tmp_path)])[0]).solution.pieces)
    match = match_pieces(Solution((), tuple(pieces)), synth.truth, truth_dir=tmp_path)
    transform = {pl.piece: pl.transform for pl in synth.truth.puzzles[0].placements}
    table = SideTable.from_pieces(pieces)
    centroid = {p.id: np.array(p.centroid) for p in pieces}
    mids = np.array([transform[match[int(p)]][:, :2] @ (pts[len(pts) // 2] + centroid[int(p)])
                     + transform[match[int(p)]][:, 2] for p, pts in zip(table.piece, table.points)])
    checked = 0
    for i in np.flatnonzero(table.is_tab):
        d = np.linalg.norm(mids - mids[i], axis=1)
        d[i] = np.inf
        j = int(np.argmin(d))
        assert d[j] < 8 and not table.is_tab[j]  # every inner tab has its blank
        assert compatible(table, np.array([i]), np.array([j]))[0, 0]
        checked += 1
    assert checked == 3 * 5 + 4 * 4  # one tab per inner cut
    cand = all_pairs(pieces)
    assert cand.pairs_scored < cand.pairs_total  # and the filters do remove pairs


def _side(bump: float, frays: int = 0) -> np.ndarray:
    """A side 100 px long with a bump ``bump`` px high; ``frays`` notches 12 px deep bitten into it (an outline
    that runs into print of the board's colour): the same corners, a longer arclength."""
    x = np.linspace(0, 100, 64)
    y = bump * np.exp(-((x - 50) / 12) ** 2)
    for k in range(frays):
        y = y - 12 * np.exp(-((x - 15 - 25 * k) / 1.5) ** 2)
    return np.stack([x, y], axis=1)


def test_the_length_prefilter_compares_corner_spans_not_frayed_arclengths():
    from jigsolve.match.prefilter import length_compatible, side_chords, side_descriptors

    sides = np.stack([_side(30), _side(-30, frays=3)])
    arc, depth = side_descriptors(sides)
    chord = side_chords(sides)
    assert arc[1] > 1.15 * arc[0]          # the frayed blank is over 12 % longer along its outline
    assert abs(chord[1] - chord[0]) < 1e-9  # and spans the same corners
    assert length_compatible(chord[0], chord[1], arc[0], arc[1], depth[0], depth[1])
    short = _side(-30)[:52]                  # a side whose corners lie 18 % closer together does not pass
    arc_s, depth_s = side_descriptors(short[None])
    assert not length_compatible(chord[0], side_chords(short[None])[0], arc[0], arc_s[0], depth[0], depth_s[0])


def test_counter_depth_of_plain_and_shouldered_sides():
    from jigsolve.match.prefilter import counter_depth, either_kind

    x = np.linspace(0, 100, 64)
    hollow = -20 * np.exp(-((x - 50) / 12) ** 2)              # a plain blank: one way only
    shoulder = hollow + 24 * np.exp(-((x - 15) / 6) ** 2)      # a shoulder sticking out farther than it goes in
    sides = np.stack([np.stack([x, hollow], 1), np.stack([x, shoulder], 1)])
    c = counter_depth(sides)
    assert c[0] == pytest.approx(0, abs=1e-9)
    assert 18 < c[1] <= 20.01   # the hollow, seen from the shoulder
    from jigsolve.match import PrefilterConfig
    np.testing.assert_array_equal(either_kind(np.array([20.0, 24.0]), c), [False, True])
    assert not either_kind(np.array([20.0, 24.0]), c, PrefilterConfig(either_kind_ratio=0)).any()


def _shouldered(side: Side, height: float, at: float) -> Side:
    """The side with a shoulder at ``at`` (0..1 along its chord) sticking out the other way from its
    farthest point, ``height`` times that point's depth from the chord."""
    p = side.points
    chord = p[-1] - p[0]
    normal = np.array([-chord[1], chord[0]]) / np.linalg.norm(chord)
    dev = (p - p[0]) @ normal
    far = dev[np.abs(dev).argmax()]
    t = (p - p[0]) @ chord / (chord @ chord)
    bump = -np.sign(far) * height * abs(far) * np.exp(-((t - at) / 0.05) ** 2)
    return Side(side.kind, points=p + bump[:, None] * normal, arclength=side.arclength)


def test_a_blank_classed_tab_by_its_shoulder_still_meets_its_tab(truth_pieces):
    """A cut with a shoulder beside the tab (0.9 of the tab's depth), and the blank's copy of it a little
    higher (1.05), as real card cuts differ: vision's farthest-point rule calls both sides tabs.  Sides
    that bulge both ways (over 0.7 of the depth) are matched as either kind, so the true mating stays the
    best candidate; with that off it is impossible."""
    from dataclasses import replace

    from jigsolve.assemble.sides import BIG, PairCost
    from jigsolve.match import PrefilterConfig
    from jigsolve.vision.sides import classify_side

    synth, pieces = truth_pieces
    tab, blank = next((a, b) for a, b in _true_mates(synth) if pieces[a[0]].sides[a[1]].kind == "tab")
    bad = list(pieces)
    for (pid, k), height, at, kind in ((tab, 0.9, 0.15, "tab"), (blank, 1.05, 0.85, "blank")):
        p = pieces[pid]
        moved = _shouldered(p.sides[k], height, at)
        quad = np.array([s.points[0] for s in p.sides])
        # what vision's rule makes of them
        assert classify_side(p.sides[k].points, quad) == kind and classify_side(moved.points, quad) == "tab"
        sides = list(p.sides)
        sides[k] = Side("tab", points=moved.points, arclength=moved.arclength)
        bad[pid] = replace(p, sides=tuple(sides))
    cand = all_pairs(bad, MatchConfig())
    cost = PairCost(bad, cand)
    i, j = cost.index[blank], cost.index[tab]
    assert list(np.flatnonzero(cand.table.either)) == sorted([i, j])
    from jigsolve.match import candidates_to_dict
    d = candidates_to_dict(cand)
    assert d["stats"]["either_kind_sides"] == 2 and d["sides"][i]["either_kind"]
    assert cand.for_side(i)[0][0] == j and cand.for_side(j)[0][0] == i   # still each other's best
    assert cost(tab, blank) == pytest.approx(cand.for_side(i)[0][1])
    assert cost.mating_motion(tab, blank) is not None
    off = all_pairs(bad, MatchConfig(prefilter=PrefilterConfig(either_kind_ratio=0)))
    assert PairCost(bad, off)(tab, blank) == BIG


@pytest.mark.slow
def test_tart_blanks_classed_tabs_find_their_true_tabs(shared_data):
    """Real photos: on tart-324 vision classes both sides of some true matings as tabs (a blank's shoulder
    sticks out farther than its hollow goes in).  Matched as either kind, each pair is mutual best; without
    that, the mating is impossible.  The pieces are found by their centroids in the photos; the pairs are
    from the solved puzzle (every cell judged right by eye)."""
    from jigsolve.assemble.sides import BIG, PairCost
    from jigsolve.match import PrefilterConfig
    from jigsolve.vision import extract_pieces

    folder = shared_data / "tart-324"
    pieces = list(extract_pieces([str(folder / f"{k}.jpg") for k in ("07", "08", "09", "10")]).solution.pieces)

    def side(photo, centroid, k):
        p = min((p for p in pieces if p.source.endswith(photo)), key=lambda p: np.hypot(*np.subtract(p.centroid,
                                                                                                     centroid)))
        assert np.hypot(*np.subtract(p.centroid, centroid)) < 5
        return p.id, k

    matings = [(side("08.jpg", (1405.7, 1911.6), 3), side("10.jpg", (979.0, 1977.0), 2)),
               (side("07.jpg", (541.9, 2336.8), 2), side("09.jpg", (239.7, 1514.9), 1))]
    cand = all_pairs(pieces, MatchConfig())
    cost = PairCost(pieces, cand)
    off = PairCost(pieces, all_pairs(pieces, MatchConfig(prefilter=PrefilterConfig(either_kind_ratio=0))))
    by_id = {p.id: p for p in pieces}
    for a, b in matings:
        assert by_id[a[0]].sides[a[1]].kind == by_id[b[0]].sides[b[1]].kind == "tab"
        i, j = cost.index[a], cost.index[b]
        assert cand.table.either[i] and cand.table.either[j]
        assert cand.for_side(i)[0][0] == j and cand.for_side(j)[0][0] == i
        assert off(a, b) == BIG


def test_a_sides_depth_over_its_chord_is_how_far_it_strays_from_straight():
    """The breakpoint repair takes a new flat side by it (depth over chord, 0 for a straight side)."""
    from jigsolve.match.prefilter import side_chords, side_descriptors

    x = np.linspace(0, 200, 101)
    bump = np.stack([x, 30 * np.exp(-((x - 100) / 20) ** 2)], axis=1)   # a tab 30 px out on a 200 px chord
    sides = np.stack([np.stack([x, np.zeros_like(x)], axis=1), bump, bump * [1, -1]])   # straight, tab, blank
    _, depth = side_descriptors(sides)
    np.testing.assert_allclose(depth / side_chords(sides), [0.0, 0.15, 0.15], atol=1e-9)


@pytest.mark.slow
def test_a_poor_side_is_scored_past_the_prefilters_and_finds_its_true_mate(shared_data):
    """Real scans: on owl-300 vision puts a corner of one side of a true mating off the tip, and the two
    chords differ by 13 %, past the pre-filter's 12 %.  Within the pre-filters both sides' best mates score
    poorly, so the two are scored together within the wider fractions; they fit within a dear mating's
    score, so the pair is kept, and the true mate comes first.  Without the widening the mating cannot be.
    All eight scans: poor is measured against the median side of the set, and on fewer the median mate is
    poorer.  The pieces are found by their centroids in the scans; the pair is from the solved puzzle (every
    cell right against feather-300's die)."""
    from jigsolve.assemble.sides import BIG, PairCost
    from jigsolve.match import PictureConfig, PrefilterConfig
    from jigsolve.vision import extract_pieces

    folder = shared_data / "owl-300"
    pieces = list(extract_pieces(sorted(str(f) for f in folder.glob("0?.jpg")), workers=2).solution.pieces)

    def side(scan, centroid, k):
        p = min((p for p in pieces if p.source.endswith(scan)), key=lambda p: np.hypot(*np.subtract(p.centroid,
                                                                                                    centroid)))
        assert np.hypot(*np.subtract(p.centroid, centroid)) < 5
        return p.id, k

    a, b = side("05.jpg", (1817.6, 1465.1), 1), side("01.jpg", (603.9, 2111.3), 2)
    pf = PrefilterConfig()
    cand = all_pairs(pieces, MatchConfig(picture=PictureConfig(mode="off")))
    cost = PairCost(pieces, cand)
    i, j = cost.index[a], cost.index[b]
    t = cand.table
    assert abs(t.chord[i] - t.chord[j]) > pf.max_length_difference * 0.5 * (t.chord[i] + t.chord[j])
    assert cand.for_side(i)[0][0] == j
    narrow = all_pairs(pieces, MatchConfig(prefilter=PrefilterConfig(poor_best_ratio=0),
                                           picture=PictureConfig(mode="off")))
    assert PairCost(pieces, narrow)(a, b) == BIG
    line = pf.poor_best_ratio * np.median(narrow.best_score[np.isfinite(narrow.best_score)])
    assert narrow.for_side(i)[0][1] > line and narrow.for_side(j)[0][1] > line
    assert cand.pairs_scored < 1.05 * narrow.pairs_scored   # the other sides are scored as before


@pytest.mark.parametrize("pair_score, kept", [(0.1, True), (0.15, False)])
def test_two_poor_sides_are_kept_past_the_prefilters_only_when_they_fit_like_a_mating(pair_score, kept):
    """Blank 2's chord is 14 % longer than every tab's, so within the pre-filters it has no mate and tab 2 only
    poor ones (5 times the median side's best).  The pair of the two is kept when it scores within
    ``wide_fit`` (12) times that median, and no pair with a side that mates well is."""
    from jigsolve.match import PrefilterConfig
    from jigsolve.match.candidates import SideTable, _widened_for_poor_sides

    n = 6
    table = SideTable(piece=np.arange(n), side=np.zeros(n, int), is_tab=np.r_[True, True, True, False, False, False],
                      points=np.zeros((n, 4, 2)), arclength=np.full(n, 130.0), depth=np.full(n, 20.0),
                      either=np.zeros(n, bool), chord=np.r_[100.0, 100.0, 100.0, 100.0, 100.0, 115.0])
    sc = np.array([[0.01, 0.05, 0.05], [0.05, 0.01, 0.05], [0.05, 0.05, pair_score]])
    results = [(0, sc, np.zeros(sc.shape, np.int16))]
    left = _widened_for_poor_sides(table, np.arange(3), np.arange(3, 6), results, PrefilterConfig())
    assert np.isfinite(sc[2, 2]) == kept
    assert not np.isfinite(sc[:2, 2]).any()      # tabs 0 and 1 mate well: blank 2 is not offered to them
    assert np.isfinite(sc[:, :2]).all() and left == 6 + kept
    off = [(0, np.array([[0.01, 0.05, 0.05], [0.05, 0.01, 0.05], [0.05, 0.05, pair_score]]), results[0][2])]
    _widened_for_poor_sides(table, np.arange(3), np.arange(3, 6), off, PrefilterConfig(poor_best_ratio=0))
    assert not np.isfinite(off[0][1][:, 2]).any()
