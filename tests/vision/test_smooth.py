import numpy as np
import pytest

from jigsolve.vision.smooth import gaussian_smooth, polyline_length, shortest_path_in_strip


def _circle(r, n=700):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.stack([r * np.cos(t), r * np.sin(t)], axis=1)


def _square(side, step=1.0):
    k = np.arange(0, side, step)
    z = np.zeros_like(k)
    return np.concatenate([np.stack([k, z], 1), np.stack([z + side, k], 1),
                           np.stack([side - k, z + side], 1), np.stack([z, side - k], 1)])


def test_circle_shrinks_to_the_inner_edge_of_the_strip():
    # The shortest closed path around a disc inside the strip [R - eps, R + eps] is the inner circle.
    path = shortest_path_in_strip(_circle(100.0), 2.0)
    assert polyline_length(path) == pytest.approx(2 * np.pi * 98.0, rel=2e-4)
    assert np.linalg.norm(path, axis=1) == pytest.approx(98.0, abs=0.05)


def test_square_cuts_each_corner_by_epsilon():
    # Each vertex keeps within eps of its own sample: a right angle is passed at eps, so the
    # path is the square moved in by eps / sqrt(2) on every side, perimeter 4 (L - sqrt(2) eps).
    path = shortest_path_in_strip(_square(200.0), 1.5)
    assert polyline_length(path) == pytest.approx(4 * (200 - np.sqrt(2) * 1.5), rel=1e-5)


def test_zigzag_within_the_strip_becomes_straight():
    x = np.linspace(0, 100, 201)
    zig = np.stack([x, 0.8 * (-1.0) ** np.arange(201)], axis=1)
    zig[0, 1] = zig[-1, 1] = 0.0
    path = shortest_path_in_strip(zig, 1.0, closed=False)
    assert polyline_length(path, closed=False) == pytest.approx(100.0, rel=1e-6)
    np.testing.assert_allclose(path[[0, -1]], zig[[0, -1]])  # the ends stay put


def test_path_stays_in_the_strip_and_removes_noise():
    rng = np.random.default_rng(1)
    noisy = _circle(80.0, 600) * (1 + rng.uniform(-0.01, 0.01, (600, 1)))
    path = shortest_path_in_strip(noisy, 1.0)
    assert np.linalg.norm(path - noisy, axis=1).max() <= 1.0 + 1e-9
    assert polyline_length(path) < polyline_length(noisy) * 0.9


def test_bad_input():
    with pytest.raises(ValueError, match="at least 3 points"):
        shortest_path_in_strip(np.zeros((2, 2)), 1.0)
    with pytest.raises(ValueError, match="finite"):
        shortest_path_in_strip(np.array([[0, 0], [1, np.nan], [2, 0]]), 1.0)
    with pytest.raises(ValueError, match="epsilon"):
        shortest_path_in_strip(_circle(5.0), -1.0)


def test_gaussian_keeps_a_large_circle():
    c = _circle(100.0)
    np.testing.assert_allclose(np.linalg.norm(gaussian_smooth(c, 2.0), axis=1), 100.0, atol=0.02)
