import numpy as np
import pytest

from jigsolve.robot.uncertainty import covariance, fourth_piece_misfit, monte_carlo, worst_case_bound


def test_a_single_rotation_swings_a_point_by_its_lever_arm():
    e = monte_carlo(np.array([[0.0, 0.0]]), np.array([10.0, 0.0]), 0.0, 0.01, n=200, uniform=True)
    # rotation about the origin: the point moves (almost) straight up or down by 10 * angle
    assert np.abs(e[:, 0]).max() < 1e-3 and np.abs(e[:, 1]).max() == pytest.approx(0.1, rel=0.05)


def test_monte_carlo_agrees_with_the_first_order_covariance():
    joints = np.array([[25.0 * k, 0.0] for k in range(1, 5)])   # a row of 5 pieces of 25 mm
    p = np.array([110.0, 5.0])
    cov = covariance(joints, p, 0.05, np.deg2rad(0.5))
    mc = np.cov(monte_carlo(joints, p, 0.05, np.deg2rad(0.5), n=6000).T)
    np.testing.assert_allclose(mc, cov, rtol=0.1, atol=1e-3)
    assert cov[1, 1] > 10 * cov[0, 0]   # along a row, rotations make the error mostly across it


def test_worst_case_bound_holds_for_every_sample_and_is_nearly_reached():
    joints = np.array([[25.0, 0.0], [50.0, 0.0], [75.0, 0.0]])
    p = np.array([100.0, 0.0])
    bound = worst_case_bound(joints, p, 0.05, np.deg2rad(0.5))
    e = np.linalg.norm(monte_carlo(joints, p, 0.05, np.deg2rad(0.5), n=4000, uniform=True), axis=1)
    assert e.max() <= bound * (1 + 1e-6)
    assert e.max() > 0.6 * bound


def test_fourth_piece_misfit_grows_with_the_rotation_error():
    a = fourth_piece_misfit(25.0, 0.05, np.deg2rad(1))
    b = fourth_piece_misfit(25.0, 0.05, np.deg2rad(3))
    assert 0 < a < b
