"""Time stages (Eq. 14): known plateaus, thresholds, Gaussians, classification."""

from __future__ import annotations

import numpy as np
import pytest

from peginhole.maths.time_stages import (
    classify,
    fit_stage_gaussians,
    segment,
    stage_log_likelihood,
)


def _plateaus(levels, lengths, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    y = np.concatenate([np.full((n, 2), lv, float) for lv, n in zip(levels, lengths, strict=True)])
    return y + rng.normal(scale=noise, size=y.shape)


def test_plateaus_separated_by_jumps_become_stages():
    y = _plateaus([0.0, 2.0, 5.0], [30, 50, 20], noise=0.05)
    phase = np.linspace(0, 1, len(y))
    bounds = segment(y, phase, l_thre=0.5, t_thre=1.0)
    np.testing.assert_array_equal(bounds, [[0, 29], [30, 79], [80, 99]])


def test_phase_threshold_splits_long_stages_and_stages_cover_everything():
    y = np.zeros((101, 2))
    phase = np.linspace(0, 1, 101)
    bounds = segment(y, phase, l_thre=1.0, t_thre=0.25)
    np.testing.assert_array_equal(bounds[:, 0], [0, 26, 52, 78])
    assert bounds[0, 0] == 0
    assert bounds[-1, 1] == 100
    np.testing.assert_array_equal(bounds[1:, 0], bounds[:-1, 1] + 1)
    # a ramp: the distance threshold sets the length
    ramp = np.column_stack([np.linspace(0, 10, 101), np.zeros(101)])
    lengths = np.diff(segment(ramp, phase, l_thre=1.05, t_thre=1.0), axis=1)[:, 0] + 1
    assert np.all(lengths[:-1] == 11)


@pytest.mark.parametrize(("l_thre", "t_thre"), [(0.0, 0.1), (-1.0, 0.1), (0.5, 0.0)])
def test_non_positive_thresholds(l_thre, t_thre):
    with pytest.raises(ValueError, match="expected positive thresholds"):
        segment(np.zeros((5, 1)), np.linspace(0, 1, 5), l_thre, t_thre)


def test_stage_gaussians_floor_and_classification():
    Y = np.stack([_plateaus([0.0, 3.0, 6.0], [20, 20, 20], noise=0.3, seed=s) for s in range(6)])
    bounds = np.array([[0, 19], [20, 39], [40, 59]])
    g = fit_stage_gaussians(Y, bounds, floor=0.5)
    np.testing.assert_allclose(g.mean[:, 0], [0.0, 3.0, 6.0], atol=0.1)
    assert np.all(np.linalg.eigvalsh(g.cov) >= 0.25 - 1e-12)
    assert classify(g, np.array([[0.1, -0.2], [2.8, 3.3], [9.0, 9.0]])).tolist() == [0, 1, 2]
    # against scipy's multivariate normal
    from scipy.stats import multivariate_normal
    y = np.array([[1.0, 2.0]])
    ll = stage_log_likelihood(g, y)
    for k in range(3):
        assert ll[0, k] == pytest.approx(multivariate_normal(g.mean[k], g.cov[k]).logpdf(y[0]))


def test_history_constraint_forbids_jumping_back():
    Y = np.stack([_plateaus([0.0, 3.0, 6.0], [20, 20, 20], noise=0.3, seed=s) for s in range(6)])
    g = fit_stage_gaussians(Y, np.array([[0, 19], [20, 39], [40, 59]]), floor=0.1)
    y = np.array([[0.0, 0.0], [0.0, 0.0]])
    assert classify(g, y).tolist() == [0, 0]
    assert classify(g, y, previous=np.array([2, -1]), max_back=1).tolist() == [1, 0]
