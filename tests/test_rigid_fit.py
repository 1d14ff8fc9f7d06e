"""Rigid-body fit against scipy's Rotation.align_vectors, masks and outlier rejection."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from peginhole.demos.rigid_bodies import square_layout
from peginhole.maths.rigid_fit import (
    fit_rigid,
    fit_rigid_with_rejection,
    layout_rank_ratio,
    temporal_outliers,
)


def _observe(rng, layout, n, noise):
    rot = Rotation.random(n, random_state=rng.integers(1 << 31))
    pos = rng.normal(scale=0.5, size=(n, 3))
    obs = np.einsum("fij,mj->fmi", rot.as_matrix(), layout) + pos[:, None, :]
    return rot, pos, obs + rng.normal(scale=noise, size=obs.shape)


@pytest.mark.parametrize("layout_kind", ["square", "random"])
def test_fit_matches_scipy_align_vectors_on_noisy_markers(layout_kind):
    rng = np.random.default_rng(1)
    layout = (square_layout(0.06, -0.07) if layout_kind == "square"
              else rng.normal(scale=0.05, size=(6, 3)))
    _, _, obs = _observe(rng, layout, 200, 3e-4)
    R, p, residual = fit_rigid(layout, obs, np.ones(obs.shape[:2]))
    for f in range(len(obs)):
        oracle, _ = Rotation.align_vectors(obs[f] - obs[f].mean(0), layout - layout.mean(0))
        np.testing.assert_allclose(R[f], oracle.as_matrix(), atol=1e-10)
        np.testing.assert_allclose(p[f], obs[f].mean(0) - oracle.apply(layout.mean(0)),
                                   atol=1e-10)
        fitted = oracle.apply(layout) + p[f]
        assert residual[f] == pytest.approx(np.sqrt(np.mean(np.sum((fitted - obs[f]) ** 2, 1))))
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)


def test_masked_markers_are_ignored_exactly():
    rng = np.random.default_rng(2)
    layout = rng.normal(scale=0.05, size=(5, 3))
    _, _, obs = _observe(rng, layout, 50, 3e-4)
    mask = rng.random(obs.shape[:2]) > 0.3
    mask[:, :3] = True
    garbage = np.where(mask[..., None], obs, np.nan)
    R, p, _ = fit_rigid(layout, garbage, mask.astype(float))
    for f in range(len(obs)):
        R1, p1, _ = fit_rigid(layout[mask[f]], obs[f : f + 1, mask[f]], np.ones((1, mask[f].sum())))
        np.testing.assert_allclose(R[f], R1[0], atol=1e-12)
        np.testing.assert_allclose(p[f], p1[0], atol=1e-12)


def test_noise_free_fit_is_exact_and_reflection_safe():
    """Coplanar markers admit a reflection; the fit must return a proper rotation."""
    rng = np.random.default_rng(3)
    layout = square_layout(0.08, 0.005)
    rot, pos, obs = _observe(rng, layout, 100, 0.0)
    R, p, residual = fit_rigid(layout, obs, np.ones(obs.shape[:2]))
    np.testing.assert_allclose(R, rot.as_matrix(), atol=1e-12)
    np.testing.assert_allclose(p, pos, atol=1e-12)
    assert residual.max() < 1e-12


def _with_outliers(rng, layout, n, size=0.01):
    rot, _pos, obs = _observe(rng, layout, n, 3e-4)
    bad = rng.integers(0, len(layout), n)
    direction = rng.normal(size=(n, 3))
    obs[np.arange(n), bad] += direction / np.linalg.norm(direction, axis=1, keepdims=True) * size
    return rot, obs, bad


def test_outlier_marker_is_rejected():
    rng = np.random.default_rng(4)
    layout = np.array([[0.03, 0.0, 0.0], [0.0, 0.04, 0.0], [-0.03, -0.01, 0.02],
                       [0.01, -0.03, -0.02], [0.0, 0.0, 0.05]])
    rot, obs, bad = _with_outliers(rng, layout, 300)
    plain_R, _, _ = fit_rigid(layout, obs, np.ones(obs.shape[:2]))
    fit = fit_rigid_with_rejection(layout, obs, outlier_threshold=0.002)
    assert fit.valid.mean() > 0.95
    assert np.mean(~fit.used[np.arange(300), bad]) > 0.95
    # where a frame is kept, it is the fit of the clean markers (the oracle knows `bad`)
    clean = np.ones(obs.shape[:2], dtype=bool)
    clean[np.arange(300), bad] = False
    oracle_R, _, _ = fit_rigid(layout, obs, clean.astype(float))
    same = np.abs(fit.R - oracle_R).reshape(300, -1).max(axis=1) < 1e-9
    assert same[fit.valid].mean() > 0.98
    err = (Rotation.from_matrix(fit.R[fit.valid]) * rot[fit.valid].inv()).magnitude()
    plain = (Rotation.from_matrix(plain_R) * rot.inv()).magnitude()
    assert np.median(plain) > 3 * np.median(err)  # the negative case must come out worse


def test_square_layout_never_gives_a_confident_wrong_pose():
    """Four coplanar markers cannot tell which one moved out of the plane: gap, not guess."""
    rng = np.random.default_rng(5)
    layout = square_layout(0.06, -0.07)
    rot, obs, _ = _with_outliers(rng, layout, 400)
    fit = fit_rigid_with_rejection(layout, obs, outlier_threshold=0.002)
    err = (Rotation.from_matrix(fit.R[fit.valid]) * rot[fit.valid].inv()).magnitude()
    assert fit.valid.mean() > 0.7
    assert np.degrees(err.max()) < 2.5
    assert (~fit.valid).any()  # some frames had to become gaps


def test_temporal_outliers_catch_ghosts_on_a_moving_marker():
    n = 240
    t = np.arange(n) / 120.0
    track = np.stack([0.1 * t, 0.05 * np.sin(3 * t), 0.02 * t**2], axis=1)[:, None, :]
    obs = track + np.random.default_rng(6).normal(scale=3e-4, size=track.shape)
    obs[[30, 100, 101], 0] += [0.006, -0.005, 0.02]
    obs[50:53, 0] = np.nan
    flagged = temporal_outliers(obs, half_window=3, threshold=0.003)
    np.testing.assert_array_equal(np.flatnonzero(flagged[:, 0]), [30, 100, 101])


def test_too_few_or_collinear_markers_make_a_gap():
    layout = np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.05, 0.0]])
    obs = np.tile(layout, (3, 1, 1)).astype(float)
    obs[0, 3] = np.nan  # the three visible markers are collinear
    obs[1, 2:] = np.nan  # only two visible
    fit = fit_rigid_with_rejection(layout, obs, outlier_threshold=0.002)
    np.testing.assert_array_equal(fit.valid, [False, False, True])
    assert np.all(np.isnan(fit.R[:2]))
    assert np.allclose(fit.R[2], np.eye(3))


def test_layout_rank_ratio():
    assert layout_rank_ratio(np.array([[0, 0, 0], [1, 1, 1], [2, 2, 2.0]])) < 1e-12
    assert layout_rank_ratio(square_layout(0.06, 0.0)) == pytest.approx(1.0)
