from dataclasses import replace

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon

from jigsolve.robot import controllers
from jigsolve.robot.controllers import attempt_mating, fine_mating, search_mating
from jigsolve.robot.experiments import SweepConfig, fits, geometric_bound, mating_pair
from jigsolve.robot.scene import SceneConfig, check_outline, convex_parts
from jigsolve.synth.cut import Cut, CutConfig
from jigsolve.verify import Verdict


@pytest.fixture(scope="module")
def pair():
    return mating_pair(SweepConfig())


@pytest.fixture(scope="module")
def wrong_piece(pair):
    """Another piece of the same cut (its tabs overlap P1) at P2's place: a wrong mating."""
    cut = Cut(CutConfig(2, 2), np.random.default_rng(SweepConfig().cut_seed))
    other = cut.piece_outline(1, 0, 60) * 25.0
    return other - Polygon(other).centroid.coords[0] + Polygon(pair[1]).centroid.coords[0]


def test_convex_partition_reproduces_the_outline(pair):
    for outline in pair:
        poly = Polygon(outline)
        parts = convex_parts(poly)
        assert 1 < len(parts) < len(outline)
        assert all(p.convex_hull.area - p.area < 1e-9 * p.area for p in parts)
        assert shapely.symmetric_difference(shapely.union_all(parts), poly).area < 1e-9 * poly.area
        assert sum(p.area for p in parts) == pytest.approx(poly.area, rel=1e-9)  # no overlaps


def test_bad_outlines_are_named():
    with pytest.raises(ValueError, match="fixed piece: the outline intersects itself"):
        check_outline(np.array([[0, 0], [1, 1], [1, 0], [0, 1.0]]), "fixed piece")
    with pytest.raises(ValueError, match="moving piece: need"):
        check_outline(np.zeros((2, 2)), "moving piece")


def test_true_mating_goes_in_and_a_wrong_one_is_blocked(pair, wrong_piece):
    fixed, moving = pair
    ok = attempt_mating(fixed, moving)
    assert ok.verdict == Verdict.CORRECT
    # the clearance is kept: penetration far below it
    assert ok.truth["max_penetration_mm"] < SceneConfig().clearance_mm / 3
    # a wrong mating: another piece of the cut (its tabs overlap P1) at P2's place
    other = wrong_piece
    assert not fits(fixed, other, 0.0)
    assert attempt_mating(fixed, other).verdict == Verdict.INCORRECT


@pytest.mark.slow
def test_decision_never_reads_the_ground_truth(pair, monkeypatch):
    # With every read of the simulator's body state made to fail, and the truth field blanked,
    # the attempt still runs and gives the same verdict and force trace: the decision uses only
    # the sensors (finger force, joint encoders).
    fixed, moving = pair
    a = attempt_mating(fixed, moving, (0, 0, 0.5), seed=3)

    def no_body(self, name):
        raise AssertionError("the decision read the simulator's body state")

    monkeypatch.setattr(controllers.mujoco.MjData, "body", no_body)
    monkeypatch.setattr(controllers, "simulator_truth", lambda sim: {})
    b = attempt_mating(fixed, moving, (0, 0, 0.5), seed=3)
    assert b.truth == {} and a.truth
    assert a.verdict == b.verdict == Verdict.CORRECT
    np.testing.assert_array_equal(a.trace["fz_n"], b.trace["fz_n"])  # same seed, same trace
    c = attempt_mating(fixed, moving, (0, 0, 0.5), seed=4)
    assert not np.array_equal(a.trace["fz_n"], c.trace["fz_n"])      # the noise is real
    # the same for the fine assembly, which also reads the torque
    monkeypatch.undo()
    d = fine_mating(fixed, moving, (0.1, 0.0, 5.0), seed=3)
    monkeypatch.setattr(controllers.mujoco.MjData, "body", no_body)
    monkeypatch.setattr(controllers, "simulator_truth", lambda sim: {})
    e = fine_mating(fixed, moving, (0.1, 0.0, 5.0), seed=3)
    assert d.verdict == e.verdict == Verdict.CORRECT and d.turned_deg == e.turned_deg
    np.testing.assert_array_equal(d.trace["tz_nmm"], e.trace["tz_nmm"])


@pytest.mark.slow
def test_verdicts_unchanged_when_the_time_step_is_halved(pair):
    fixed, moving = pair
    half = replace(SceneConfig(), timestep=SceneConfig().timestep / 2)
    for err in [(0, 0, 0), (0.05, 0, 0.5), (0, 0, 3.0)]:
        assert attempt_mating(fixed, moving, err).verdict == attempt_mating(fixed, moving, err, half).verdict


def test_simulation_never_beats_the_geometric_bound(pair):
    fixed, moving = pair
    bound = geometric_bound(fixed, moving, sign=1, search_mm=0.6, step_mm=0.1, iters=6)
    assert 0 < bound < 10
    assert attempt_mating(fixed, moving, (0, 0, bound + 0.5)).verdict != Verdict.CORRECT


@pytest.mark.slow
def test_transition_moves_remove_the_translation_error(pair):
    fixed, moving = pair
    err = (0.4, -0.3, 1.0)   # past the clearance: the guarded move alone is blocked
    assert attempt_mating(fixed, moving, err).verdict == Verdict.INCORRECT
    r = search_mating(fixed, moving, err, seed=1)
    assert r.verdict == Verdict.CORRECT and r.slides >= 1
    assert abs(r.truth["p2_bottom_mm"]) < 0.1          # the simulator agrees: P2 is down on the table
    # halving the time step gives the same verdict
    half = replace(SceneConfig(), timestep=SceneConfig().timestep / 2)
    assert search_mating(fixed, moving, err, half, seed=1).verdict == Verdict.CORRECT


@pytest.mark.slow
def test_transition_moves_do_not_force_a_wrong_mating(pair, wrong_piece):
    fixed, moving = pair
    other = wrong_piece
    r = search_mating(fixed, other, (0.1, 0.1, 0.5), seed=2)
    assert r.verdict == Verdict.INCORRECT and r.slides > 3


@pytest.mark.slow
def test_assembling_a_solution_checks_every_mating_and_catches_a_swap():
    from jigsolve.model import PuzzleSolution, Solution
    from jigsolve.robot.assembly import assemble_in_simulation, draw_assembly
    from jigsolve.synth import SynthConfig, make_synth

    truth = make_synth(SynthConfig(cut=CutConfig(2, 3), seed=4)).truth
    results, outlines = assemble_in_simulation(truth, seed=1)
    assert [r.verdict for r in results[1:]] == [Verdict.CORRECT] * 5 and results[0].neighbour is None
    assert draw_assembly(results, outlines).shape[2] == 3
    # Swap the pieces of two cells (keeping each cell's transform): a wrong solution.
    pz = truth.puzzles[0]
    pl = sorted(pz.placements, key=lambda p: (p.row, p.col))
    a, b = pl[1], pl[4]
    src = {p.id: np.asarray(p.outline, float).mean(axis=0) for p in truth.pieces}

    def put(piece, cell):  # ``piece`` at ``cell``'s place: its centre where that cell's piece had its centre
        T = cell.transform.copy()
        T[:, 2] = cell.transform[:, :2] @ src[cell.piece] + cell.transform[:, 2] - T[:, :2] @ src[piece]
        return replace(cell, piece=piece, transform=T)

    swapped = [put(b.piece, p) if p is a else put(a.piece, p) if p is b else p for p in pl]
    wrong = Solution((PuzzleSolution(pz.rows, pz.cols, tuple(swapped)),), truth.pieces, (), (), truth.stats)
    res, _ = assemble_in_simulation(wrong, seed=1)
    bad = {r.piece for r in res if r.verdict == Verdict.INCORRECT}
    assert bad and bad <= {a.piece, b.piece} | {r.piece for r in res if r.neighbour in (a.piece, b.piece)}


@pytest.mark.slow
def test_four_piece_block_and_the_misalignment_the_fourth_piece_meets():
    from jigsolve.robot.experiments import four_piece_assembly, moved

    r = four_piece_assembly(seed=3)
    assert r["verdicts"] == ["correct"] * 3 and r["success"]
    assert 0 <= r["corner_misfit_mm"] <= r["misfit_bound_mm"]
    square = np.array([[0, 0], [2, 0], [2, 2], [0, 2.0]])
    np.testing.assert_allclose(moved(square, (1.0, 0.0, np.pi / 2)), [[3, 0], [3, 2], [1, 2], [1, 0]], atol=1e-12)


def test_pose_outside_the_work_envelope_is_refused(pair):
    fixed, moving = pair
    with pytest.raises(ValueError, match="outside the robot's work envelope"):
        attempt_mating(fixed, moving + 500.0)
    # the puzzle's place on the table does not matter: the scene is built about P1
    assert attempt_mating(fixed + 120.0, moving + 120.0).verdict == Verdict.CORRECT


def test_an_unstable_simulation_is_reported_not_judged(pair, monkeypatch):
    fixed, moving = pair
    monkeypatch.setattr(controllers.PairSim, "step", lambda self: (_ for _ in ()).throw(
        controllers.SimulationUnstable("diverged")))
    with pytest.raises(controllers.SimulationUnstable):
        attempt_mating(fixed, moving)
    from jigsolve.robot.experiments import rotation_sweep
    res = rotation_sweep([0.0], trials=2)
    assert res[0.0]["unstable"] == 2 and sum(res[0.0]["verdicts"].values()) == 0


def test_final_state_is_rendered_offscreen_with_verdict_colours(pair):
    from jigsolve.robot.render import render_final_state

    fixed, moving = pair
    img = render_final_state({1: fixed, 2: moving}, {1: None, 2: "correct"}, width=320, height=240)
    if img is None:
        pytest.skip("no OpenGL context for MuJoCo's offscreen renderer on this machine")
    assert img.shape == (240, 320, 3)
    # the moving piece (right half) is green, the fixed one (left half) grey
    right, left = img[100:140, 200:240].reshape(-1, 3).mean(axis=0), img[100:140, 80:120].reshape(-1, 3).mean(axis=0)
    assert right[1] > right[0] + 40 and abs(float(left[1]) - float(left[0])) < 25


@pytest.mark.slow
@pytest.mark.parametrize("sign", [1, -1])
def test_fine_assembly_turns_back_against_the_elbow_hit(pair, sign):
    # 5 degrees: past the geometric bound (about 3.5), so no planar move at that turn can mate the pieces
    fixed, moving = pair
    err = (0.1, -0.1, sign * 5.0)
    assert search_mating(fixed, moving, err, seed=1).verdict == Verdict.INCORRECT
    r = fine_mating(fixed, moving, err, seed=1)
    assert r.verdict == Verdict.CORRECT
    assert -sign * r.turned_deg >= 1.5                   # turned against the error, from the torque alone
    assert abs(r.truth["p2_bottom_mm"]) < 0.1            # the simulator agrees: down on the table


@pytest.mark.slow
def test_fine_assembly_does_not_force_a_wrong_mating(pair, wrong_piece):
    fixed, moving = pair
    other = wrong_piece
    r = fine_mating(fixed, other, (0.1, 0.1, 0.5), seed=2)
    assert r.verdict == Verdict.INCORRECT


def test_pitch_lowers_the_edge_nearest_p1_and_the_tilted_approach_mates(pair):
    fixed, moving = pair
    sim = controllers.PairSim(fixed, moving, SceneConfig(), controllers.GuardedMoveConfig(), 0)
    sim.place(0, 0, 8, 0.0, np.deg2rad(5))
    sim.settle(0.05)
    b = sim.data.body("p2")
    R = b.xmat.reshape(3, 3)
    u = controllers._away_from(fixed, moving)
    near, far = ((b.xpos + R @ np.r_[d * u, 0.0] * 1e-3)[2] for d in (-10.0, 10.0))
    assert far - near == pytest.approx(20e-3 * np.sin(np.deg2rad(5)), rel=0.05)   # the near edge is down
    # the tilted approach removes a translation error past the clearance, and ends level on the table
    tilted = replace(controllers.TransitionConfig(), tilt_deg=3.0)
    r = search_mating(fixed, moving, (0.4, -0.3, 1.0), trans=tilted, seed=1)
    assert r.verdict == Verdict.CORRECT and r.slides >= 1
    assert abs(r.truth["p2_bottom_mm"]) < 0.1


def test_centring_finds_four_edges_and_leaves_p2_midway(pair):
    fixed, moving = pair
    r = search_mating(fixed, moving, (0.2, -0.1, 0.3), seed=3)
    assert r.verdict == Verdict.CORRECT
    (e1, e2), (e3, e4) = r.edges_mm
    assert None not in (e1, e2, e3, e4)
    assert 0.05 < e1 - e2 < 1.2 and 0.05 < e3 - e4 < 1.2    # free play: a little more than the clearance
    u = controllers._away_from(fixed, moving)
    v = np.array([-u[1], u[0]])
    xy = np.asarray(r.placed[:2])                         # the encoders, where P2 was left
    # midway, to within what the slanted walls push it along u while it is centred along v
    assert xy @ u == pytest.approx(0.5 * (e1 + e2), abs=0.05)
    assert xy @ v == pytest.approx(0.5 * (e3 + e4), abs=0.05)
    # the encoders say where P2 is: the simulator agrees
    np.testing.assert_allclose(r.placed, r.truth["p2_motion"], atol=1e-3)


@pytest.mark.slow
def test_a_piece_beside_p1_held_by_friction_is_not_judged_mated():
    # From the benchmark's confusion matrix (3 x 3 cut, seed 101): another piece at the mate's place drops
    # beside P1, and pulling it meets the friction of the robot's weight on the table, like a held tab.
    cut = Cut(CutConfig(3, 3), np.random.default_rng(101))
    fixed = cut.piece_outline(1, 1, 60) * 25.0
    mate_mm = cut.piece_outline(1, 2, 60) * 25.0
    other = cut.piece_outline(0, 2, 60) * 25.0
    other = other - Polygon(other).centroid.coords[0] + Polygon(mate_mm).centroid.coords[0]
    err = (0.1, -0.1, 0.5)
    no_walls = replace(controllers.TransitionConfig(), centre=False)
    assert search_mating(fixed, other, err, trans=no_walls, seed=1).verdict == Verdict.CORRECT   # the old fault
    r = search_mating(fixed, other, err, seed=1)
    assert r.verdict == Verdict.INCORRECT
    assert any(e is None for pair in r.edges_mm for e in pair)
    assert search_mating(fixed, mate_mm, err, seed=1).verdict == Verdict.CORRECT
