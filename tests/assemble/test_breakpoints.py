import pytest
import numpy as np

from jigsolve.assemble import AssemblyConfig, assemble
from jigsolve.assemble.breakpoints import (BreakpointRepairConfig, repair_breakpoints, repair_rounds,
                                          suspect_limit)
from jigsolve.match import all_pairs
from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
from jigsolve.vision import collect_inputs, extract_pieces
from jigsolve.vision.pipeline import other_breakpoints


def _pieces(tmp_path):
    synth = make_synth(SynthConfig(cut=CutConfig(4, 5), scan=ScanConfig(px=150, per_sheet=20), seed=6))
    synth.write(tmp_path)
    return synth, list(extract_pieces(collect_inputs([str(tmp_path)])[0]).solution.pieces)


@pytest.mark.slow
def test_wrong_breakpoints_are_mended_by_matching(tmp_path):
    synth, pieces = _pieces(tmp_path)
    assert repair_breakpoints(pieces, all_pairs(pieces)) == (pieces, [])   # right corners: nothing to mend
    # Give an interior piece wrong corners: a next-best choice that keeps its four sides tabs and blanks.
    victim = next(p for p in pieces if p.kind == "interior")
    wrong = next(a for a in other_breakpoints(victim)
                 if all(s.kind != "flat" for s in a.sides)
                 and np.abs(np.sort(a.corners, axis=0) - np.sort(victim.corners, axis=0)).max() > 10)
    broken = [wrong if p.id == victim.id else p for p in pieces]
    mended, log = repair_breakpoints(broken, all_pairs(broken))
    assert [r["piece"] for r in log] == [victim.id] and log[0]["after"] < log[0]["before"]
    fixed = next(p for p in mended if p.id == victim.id)
    np.testing.assert_allclose(np.sort(fixed.corners, axis=0), np.sort(victim.corners, axis=0), atol=3.0)
    assert all(s.colours is not None for s in fixed.sides)      # the picture along the sides carried over
    # the solver mends it on its own: a complete solution; switched off, the wrong sides cannot mate
    from jigsolve.score import score

    asm = assemble(broken, AssemblyConfig())
    assert asm.solution.stats["assembly"]["breakpoints_repaired"][0]["piece"] == victim.id
    assert asm.complete and score(asm.solution, synth.truth, truth_dir=tmp_path).perfect
    off = assemble(broken, AssemblyConfig(breakpoints=BreakpointRepairConfig(enabled=False)))
    assert not off.complete and off.solution.stats["assembly"]["impossible_matings"] > 0


def _wrong_choice(piece):
    return next(a for a in other_breakpoints(piece) if all(s.kind != "flat" for s in a.sides)
                and np.abs(np.sort(a.corners, axis=0) - np.sort(piece.corners, axis=0)).max() > 10)


@pytest.mark.slow
def test_neighbours_with_wrong_breakpoints_are_mended_in_rounds(tmp_path):
    # Two mates with wrong corners hide each other's true side: a round mends the one whose other sides
    # match, and the next round, on the new scores, its neighbour (shining-500, issue 19).
    _, pieces = _pieces(tmp_path)
    cand = all_pairs(pieces)
    t = cand.table
    interior = {p.id for p in pieces if p.kind == "interior"}
    mates = {tuple(sorted((int(t.piece[i]), int(t.piece[j])))) for i, j in enumerate(cand.best_mate) if j >= 0}
    more = 0
    for a, b in sorted(m for m in mates if set(m) <= interior):
        broken = [_wrong_choice(p) if p.id in (a, b) else p for p in pieces]
        _, once = repair_breakpoints(broken, all_pairs(broken))
        mended, _, log = repair_rounds(broken, all_pairs(broken), all_pairs, workers=2)   # two processes share them
        assert {r["piece"] for r in once} <= {r["piece"] for r in log} <= {a, b}
        more += len(log) > len(once)
        for r in log:   # mended back to the true corners
            right = next(p for p in pieces if p.id == r["piece"])
            fixed = next(p for p in mended if p.id == r["piece"])
            np.testing.assert_allclose(np.sort(fixed.corners, axis=0), np.sort(right.corners, axis=0), atol=3.0)
    assert more >= 1


def test_the_suspect_limit_grows_with_the_pieces():
    cfg = BreakpointRepairConfig()
    assert suspect_limit(48, cfg) == cfg.max_suspects and suspect_limit(500, cfg) == int(500 * cfg.max_suspect_share)


def _crop(scan, rows: slice, cols: slice, out) -> str:
    from jigsolve.files import write_image
    from jigsolve.vision import read_image

    write_image(out, read_image(str(scan))[rows, cols])
    return str(out)


@pytest.fixture
def chamfered_crop(shared_data, tmp_path):
    # feather-300 02.jpg: a piece whose top-right corner is cut on a slant, a blunt turn of about 130 degrees
    # that rounds to 150-160 over the corner arm; vision puts that corner on the top blank's shoulder, and
    # before, the repair's choices did not hold the true one (issue 19: the wrong cells round pieces 51 and 112)
    return _crop(shared_data / "feather-300" / "02.jpg", slice(760, 1360), slice(0, 562), tmp_path / "chamfered.png")


TRUE_CORNERS = np.array([[373, 431], [378, 192], [159, 157], [144, 426]])   # crop px, by eye


def _farthest_corner(choice, truth=TRUE_CORNERS) -> float:
    return max(float(np.min(np.hypot(*(np.asarray(choice.corners) - c).T))) for c in truth)


def _choices(crop, corners):
    from jigsolve.vision.pipeline import VisionConfig

    pieces = extract_pieces([crop]).solution.pieces
    piece = min(pieces, key=lambda p: np.hypot(p.centroid[0] - 262, p.centroid[1] - 300))
    return piece, other_breakpoints(piece, VisionConfig(corners=corners), top=BreakpointRepairConfig().alternatives)


def test_a_blunt_chamfered_corner_is_among_the_repairs_choices(chamfered_crop):
    piece, choices = _choices(chamfered_crop, BreakpointRepairConfig().corners)
    assert _farthest_corner(piece) > 40           # vision's own corners: one on the blank's shoulder
    right = [c for c in choices if _farthest_corner(c) < 8]
    assert right and [s.kind for s in right[0].sides] == ["blank", "blank", "tab", "tab"]   # as on the scan


def test_with_vision_s_turn_limit_the_chamfered_corner_is_missed(chamfered_crop):
    from dataclasses import replace

    _, choices = _choices(chamfered_crop, replace(BreakpointRepairConfig().corners, max_turn_angle=150.0))
    assert min(_farthest_corner(c) for c in choices) > 40


def test_many_repairs_are_summed_up_in_one_line():
    from jigsolve.assemble.solve import _repair_message

    few = _repair_message([{"piece": 3, "before": 9.5, "after": 0.9}])
    assert few == "breakpoints moved on piece 3 (its sides' best matings 9.5 -> 0.9 x the median)"
    many = _repair_message([{"piece": p, "before": 10.0 + p, "after": 1.0} for p in range(20, 0, -1)])
    assert many.startswith("breakpoints moved on 20 pieces (their sides' best matings 20.5 -> 1 x the median")
    assert many.endswith(": " + ", ".join(map(str, range(1, 21)))) and len(many) < 250


def _side(kind, bulge):
    from jigsolve.model import Side

    x = np.linspace(0.0, 200.0, 64)
    return Side(kind, points=np.stack([x, bulge * np.exp(-((x - 100) / 25) ** 2)], axis=1))


@pytest.mark.parametrize("own, new, kept", [
    (["tab", "blank", "tab", "blank"], [("tab", 40), ("blank", -40), ("tab", 40), ("blank", -40)], True),
    (["tab", "blank", "tab", "blank"], [("tab", 40), ("blank", -40), ("flat", 2), ("blank", -40)], True),
    (["tab", "blank", "tab", "blank"], [("tab", 40), ("blank", -40), ("flat", 12), ("blank", -40)], False),
    (["tab", "blank", "tab", "blank"], [("tab", 40), ("flat", 2), ("flat", 2), ("blank", -40)], False),
    (["flat", "blank", "tab", "blank"], [("tab", 40), ("blank", -40), ("tab", 40), ("blank", -40)], False),
    # an edge piece may become a corner: a second flat side beside the first, both within 0.06 of their chords
    (["flat", "blank", "tab", "blank"], [("flat", 2), ("flat", 2), ("tab", 40), ("blank", -40)], True),
    (["flat", "blank", "tab", "blank"], [("flat", 10), ("blank", -40), ("tab", 40), ("flat", 10)], True),
    (["flat", "blank", "tab", "blank"], [("flat", 14), ("blank", -40), ("tab", 40), ("flat", 2)], False),
    (["flat", "blank", "tab", "blank"], [("flat", 2), ("blank", -40), ("flat", 2), ("blank", -40)], False),
    (["flat", "flat", "tab", "blank"], [("flat", 2), ("flat", 2), ("flat", 2), ("blank", -40)], False),
])
def test_new_breakpoints_keep_the_frame_or_add_one_straight_side(own, new, kept):
    from jigsolve.assemble.breakpoints import _frame_kept

    # 2 px off a 200 px chord is a cut frame side; 12 px (0.06) passes vision's flat test but not an interior
    # piece's new flat side (0.03); an edge piece's two, 10 px (0.05) passes and 14 px (0.07) does not
    assert _frame_kept(own, [_side(k, b) for k, b in new], BreakpointRepairConfig()) is kept


@pytest.fixture
def trapezoid_crop(shared_data, tmp_path):
    # animals-513 06.jpg: an edge piece cut as a trapezoid (its top side slants 20 degrees); vision puts two
    # corners on tab necks and reads it as interior, so the frame lacked it (issue 19: 81 of 88 frame pieces)
    return _crop(shared_data / "animals-513" / "06.jpg", slice(2700, 3060), slice(270, 600), tmp_path / "trap.png")


TRAPEZOID_CORNERS = np.array([[64, 176], [64, 275], [266, 266], [260, 98]])   # crop px, by eye


def test_a_trapezoid_frame_piece_read_as_interior_may_become_an_edge_piece(trapezoid_crop):
    from jigsolve.assemble.breakpoints import _frame_kept
    from jigsolve.vision.pipeline import VisionConfig

    cfg = BreakpointRepairConfig()
    [piece] = extract_pieces([trapezoid_crop]).solution.pieces
    assert piece.kind == "interior" and _farthest_corner(piece, TRAPEZOID_CORNERS) > 50
    right = [c for c in other_breakpoints(piece, VisionConfig(corners=cfg.corners), top=cfg.alternatives)
             if _farthest_corner(c, TRAPEZOID_CORNERS) < 10]
    assert right and [s.kind for s in right[0].sides].count("flat") == 1
    assert _frame_kept([s.kind for s in piece.sides], right[0].sides, cfg)


@pytest.mark.slow
def test_matchability_memo_and_bound_leave_the_value(tmp_path):
    # Choices of one piece's breakpoints share sides: each side is scored once (the memo), and a choice whose
    # first sides already show it worse than the bound is left with a value still at least the bound.
    from jigsolve.assemble.breakpoints import _matchability, _median_best
    from jigsolve.match import MatchConfig

    _, pieces = _pieces(tmp_path)
    cand = all_pairs(pieces)
    median = _median_best(cand)
    piece = next(p for p in pieces if p.kind == "interior")
    choices = [piece, *other_breakpoints(piece, top=6, colours=False)]

    def value(p, memo, bound=np.inf):
        return _matchability(np.stack([s.points for s in p.sides]), [s.kind for s in p.sides], p.id, cand,
                             MatchConfig(), median, memo, bound)

    fresh = [value(p, {}) for p in choices]
    memo: dict = {}
    assert [value(p, memo) for p in choices] == fresh
    assert len(memo) < 4 * len(choices)          # shared sides were scored once
    assert fresh[0] < 2.0                        # the true corners' sides match like true mates
    assert value(piece, {}, bound=2 * fresh[0]) == fresh[0]     # a bound above the value leaves it
    for p, v in zip(choices[1:], fresh[1:]):
        assert value(p, {}, bound=0.5 * v) >= 0.5 * v           # one below: at least the bound
    with_colours = other_breakpoints(piece, top=6)
    from jigsolve.vision.pipeline import carried_colours
    for a, b in zip(with_colours, choices[1:]):
        c = carried_colours(b, piece)
        for s, t in zip(a.sides, c.sides):
            np.testing.assert_array_equal(s.colours, t.colours)


@pytest.mark.slow
def test_a_corner_read_as_an_edge_piece_is_mended_into_a_corner(similar_pictured):
    # --similar 6 x 8 astronaut on black, seed 1 (`benchmarks/solve.py --part picture`): a corner piece's print is
    # as dark as the board, its outline wobbles, and vision put one corner on a flat side, so it came out an edge
    # piece with a side that mates nothing; 3 corners, and the puzzle was assembled without a frame, wrong
    _, pieces = similar_pictured(6, 8, 1, "black")
    assert sum(p.kind == "corner" for p in pieces) == 3
    cand = all_pairs(pieces)
    mended, log = repair_breakpoints(pieces, cand)
    assert sum(p.kind == "corner" for p in mended) == 4
    [corner] = [p for p in mended if p.kind == "corner" and next(q for q in pieces if q.id == p.id).kind == "edge"]
    assert corner.id in [r["piece"] for r in log]
    off = BreakpointRepairConfig(corner_flat_deviation=0.03)   # the interior piece's limit: not straight enough
    assert sum(p.kind == "corner" for p in repair_breakpoints(pieces, cand, cfg=off)[0]) == 3
