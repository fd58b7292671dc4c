import os

import numpy as np
import pytest

from jigsolve.parallel import Forked


def _count(n, scale, progress=None):
    for k in range(n):
        if progress:
            progress(k + 1, n)
    return scale * np.arange(n)


def _fails(progress=None):
    raise ValueError("no four corners")


def _dies(progress=None):
    os._exit(3)


def test_forked_jobs_give_their_results_in_order_and_their_progress_summed():
    seen = []
    with Forked([(_count, (50, 2)), (_count, (30, 3))]) as jobs:
        out = jobs.results(lambda d, n: seen.append((d, n)))
    np.testing.assert_array_equal(out[0], 2 * np.arange(50))
    np.testing.assert_array_equal(out[1], 3 * np.arange(30))
    assert seen and seen[-1] == (80, 80)                   # both jobs' last report, summed
    assert all(d <= n <= 80 for d, n in seen)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)   # each job's count only grows


def test_a_failing_job_is_raised_in_the_parent_with_its_error():
    with pytest.raises(RuntimeError, match="ValueError: no four corners"):
        with Forked([(_count, (5, 1)), (_fails, ())]) as jobs:
            jobs.results()


def test_a_job_whose_process_dies_is_reported_not_waited_for():
    with pytest.raises(RuntimeError, match="ended without its result \\(exit code 3\\)"):
        with Forked([(_dies, ())]) as jobs:
            jobs.results()


def test_without_fork_the_jobs_run_in_the_parent(monkeypatch):
    monkeypatch.setattr("multiprocessing.get_all_start_methods", lambda: ["spawn"])
    with Forked([(_count, (4, 5))]) as jobs:
        assert not jobs.processes
        np.testing.assert_array_equal(jobs.results()[0], [0, 5, 10, 15])
