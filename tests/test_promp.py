"""ProMP against movement_primitives; batched conditioning; sampling statistics."""

from __future__ import annotations

import numpy as np
import pytest

from peginhole.maths.promp import ProMP, basis, ridge_weights

mp = pytest.importorskip("movement_primitives.promp")

N_BASIS = 10


def _demos(seed, n=8, T=120, D=4):
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 1, T)
    Y = np.stack([np.column_stack([a * np.sin(2 * np.pi * (t + s)) + b * t
                                   for a, s, b in rng.normal(size=(D, 3))])
                  for _ in range(n)]) + rng.normal(scale=0.02, size=(n, T, D))
    return t, Y


def test_ridge_weights_match_movement_primitives():
    """Equal weights also mean equal bases (centres, widths, normalisation)."""
    t, Y = _demos(0)
    oracle = mp.ProMP(n_dims=4, n_weights_per_dim=N_BASIS)
    ours = ridge_weights(basis(t, N_BASIS, 0.7), Y, 1e-8)
    for i in range(len(Y)):
        theirs = oracle.weights(t.copy(), Y[i], lmbda=1e-8).reshape(4, N_BASIS)
        np.testing.assert_allclose(ours[i], theirs, atol=1e-6)


def _oracle_from(model: ProMP, dims=None):
    """A movement_primitives ProMP with our fitted weight distribution."""
    if model.joint:
        o = mp.ProMP(n_dims=model.n_dims, n_weights_per_dim=N_BASIS)
        return o.from_weight_distribution(model.mean_w.ravel().copy(), model.cov_w.copy())
    return [mp.ProMP(n_dims=1, n_weights_per_dim=N_BASIS).from_weight_distribution(
        model.mean_w[d].copy(), model.cov_w[d].copy()) for d in range(model.n_dims)]


def test_conditioning_matches_movement_primitives_independent():
    t, Y = _demos(1)
    model = ProMP.fit(t, Y, N_BASIS, ridge=1e-8)
    rng = np.random.default_rng(1)
    phases, values = rng.uniform(0, 1, 5), rng.normal(size=(5, 4))
    mean_w, cov_w = model.condition(phases, values, 1e-3)
    oracles = _oracle_from(model)
    for b in range(5):
        for d in range(4):
            c = oracles[d].condition_position(np.array([values[b, d]]), np.array([[1e-3]]),
                                              t=phases[b])
            np.testing.assert_allclose(mean_w[b, d], c.weight_mean, atol=1e-6)
            np.testing.assert_allclose(cov_w[b, d], c.weight_cov, atol=1e-6)


def test_conditioning_matches_movement_primitives_joint():
    t, Y = _demos(2)
    model = ProMP.fit(t, Y, N_BASIS, ridge=1e-8, regulariser=1e-6, joint=True)
    rng = np.random.default_rng(2)
    phases, values = rng.uniform(0, 1, 4), rng.normal(size=(4, 4))
    mean_w, cov_w = model.condition(phases, values, 1e-3)
    oracle = _oracle_from(model)
    for b in range(4):
        c = oracle.condition_position(values[b], 1e-3 * np.eye(4), t=phases[b])
        np.testing.assert_allclose(mean_w[b].ravel(), c.weight_mean, atol=1e-6)
        np.testing.assert_allclose(cov_w[b], c.weight_cov, atol=1e-6)
        # the mean trajectory of the conditioned model, through both APIs
        traj = c.mean_trajectory(t.copy())
        np.testing.assert_allclose(basis(t, N_BASIS, 0.7) @ mean_w[b].T, traj, atol=1e-6)


@pytest.mark.parametrize("joint", [False, True])
def test_conditioned_mean_equals_the_weight_update(joint):
    t, Y = _demos(3)
    model = ProMP.fit(t, Y, N_BASIS, regulariser=1e-6, joint=joint)
    rng = np.random.default_rng(3)
    via, target, y = rng.uniform(0, 1, 50), rng.uniform(0, 1, 50), rng.normal(size=(50, 4))
    dims = np.array([True, True, False, True])
    mean_w, _ = model.condition(via, y, 1e-4, dims=dims)
    expected = np.einsum("bn,bdn->bd", basis(target, N_BASIS, 0.7), mean_w)
    mean, gain = model.conditioned_mean(via, y, 1e-4, target, dims=dims)
    np.testing.assert_allclose(mean, expected, atol=1e-9)
    assert gain.shape == (50, 4)
    assert np.all(gain[:, 2] == 0)
    # batched equals one call per via point
    for b in range(0, 50, 17):
        single, _ = model.conditioned_mean(via[b:b + 1], y[b:b + 1], 1e-4, target[b:b + 1], dims)
        np.testing.assert_allclose(single[0], mean[b], atol=1e-12)


def test_conditioning_passes_through_the_via_point():
    t, Y = _demos(4)
    model = ProMP.fit(t, Y, N_BASIS)
    mean, gain = model.conditioned_mean([0.4], [[1.0, -1.0, 0.5, 2.0]], 1e-10, [0.4])
    np.testing.assert_allclose(mean[0], [1.0, -1.0, 0.5, 2.0], atol=1e-5)
    np.testing.assert_allclose(gain, 1.0, atol=1e-5)
    _, g = model.conditioned_mean([0.1], [[5.0, 5.0, 5.0, 5.0]], 1e-4, [0.9],
                                        gain_clip=(0.0, 1.0))
    assert np.all((g >= 0) & (g <= 1))


@pytest.mark.parametrize("joint", [False, True])
def test_sample_statistics_match_the_model(joint):
    t, Y = _demos(5)
    model = ProMP.fit(t, Y, N_BASIS, regulariser=1e-8, joint=joint)
    samples = model.sample(t, 4000, np.random.default_rng(5))
    mean, var = model.mean(t), model.var(t)
    se = np.sqrt(var / 4000)
    assert np.all(np.abs(samples.mean(axis=0) - mean) < 5 * se + 1e-9)
    np.testing.assert_allclose(samples.var(axis=0), var, rtol=0.15, atol=1e-9)
    # the model's spread matches the demonstrations' (MLE), the negative case is far off
    demo_var = Y.var(axis=0).mean()
    assert 0.7 < var.mean() / demo_var < 1.1
    assert ProMP.fit(t, Y[:, :, :] * 0.2, N_BASIS).var(t).mean() < 0.1 * demo_var


def test_seeded_sampling_is_reproducible():
    t, Y = _demos(6)
    model = ProMP.fit(t, Y, N_BASIS)
    a = model.sample(t, 3, np.random.default_rng(7))
    b = model.sample(t, 3, np.random.default_rng(7))
    np.testing.assert_array_equal(a, b)
