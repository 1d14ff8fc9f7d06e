"""Time stages of an aligned demonstration set (Eq. 14) and their Gaussians.

A stage starting at ``t_start`` extends while every point stays within ``l_thre`` of
the point at ``t_start`` and ``t - t_start <= t_thre`` (the paper prints
``t_s - t_s``; read as ``t_s - t_start``); the longest such stage is taken, and the
next one starts after it. Each stage gets a Gaussian fitted to all demonstration
samples inside it, with an eigenvalue floor so that no stage is sharper than
``floor`` (standard deviation, standardised units) in any direction.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


def segment(mean: np.ndarray, phase: np.ndarray, l_thre: float, t_thre: float) -> np.ndarray:
    """Stage boundaries on a mean trajectory.

    Parameters
    ----------
    mean : (T, D) mean trajectory, standardised features.
    phase : (T,) increasing phases.
    l_thre : distance threshold (standardised units); t_thre : phase-span threshold.

    Returns
    -------
    (K, 2) int array of inclusive ``[start, end]`` sample indices, covering ``0..T-1``.
    """
    if l_thre <= 0 or t_thre <= 0:
        raise ValueError(f"l_thre and t_thre: expected positive thresholds, found "
                         f"{l_thre!r} and {t_thre!r}")
    bounds = []
    start, n = 0, len(mean)
    while start < n:
        ok = (np.linalg.norm(mean[start:] - mean[start], axis=1) <= l_thre) & (
            phase[start:] - phase[start] <= t_thre)
        violation = np.flatnonzero(~ok)
        end = start + (violation[0] - 1 if len(violation) else n - 1 - start)
        bounds.append((start, end))
        start = end + 1
    return np.array(bounds, dtype=int)


class StageGaussians(NamedTuple):
    """Per-stage Gaussians over the likelihood dimensions.

    mean : (K, D) ; cov : (K, D, D) ; chol : (K, D, D) lower Cholesky factors of cov.
    """

    mean: np.ndarray
    cov: np.ndarray
    chol: np.ndarray


def fit_stage_gaussians(Y: np.ndarray, bounds: np.ndarray, floor: float) -> StageGaussians:
    """Fit ``N(μ_k, Σ_k)`` to the samples of all demonstrations inside each stage.

    Parameters
    ----------
    Y : (N, T, D) aligned demonstrations, standardised, likelihood dimensions only.
    bounds : (K, 2) inclusive stage bounds (:func:`segment`).
    floor : smallest standard deviation of any stage in any direction.
    """
    means, covs = [], []
    for start, end in bounds:
        samples = Y[:, start:end + 1].reshape(-1, Y.shape[2])
        mu = samples.mean(axis=0)
        c = samples - mu
        cov = c.T @ c / len(samples)
        vals, vecs = np.linalg.eigh(cov)
        cov = (vecs * np.maximum(vals, floor**2)) @ vecs.T
        means.append(mu)
        covs.append(0.5 * (cov + cov.T))
    cov = np.array(covs)
    return StageGaussians(np.array(means), cov, np.linalg.cholesky(cov))


def stage_log_likelihood(g: StageGaussians, y: np.ndarray) -> np.ndarray:
    """Log-densities ``(B, K)`` of states ``y (B, D)`` under every stage Gaussian."""
    diff = y[:, None, :] - g.mean[None]  # (B, K, D)
    D = g.mean.shape[1]
    z = np.einsum("kde,bke->bkd", np.linalg.inv(g.chol), diff)  # whitened residuals
    log_det = 2.0 * np.log(np.diagonal(g.chol, axis1=1, axis2=2)).sum(axis=1)
    return -0.5 * (np.sum(z**2, axis=2) + log_det + D * np.log(2.0 * np.pi))


def classify(g: StageGaussians, y: np.ndarray, previous: np.ndarray | None = None,
             max_back: int = 1) -> np.ndarray:
    """Most likely stage per state, ``(B,)`` int.

    With ``previous`` (the stage of the last step, ``(B,)``, -1 for none), a stage may
    not move back by more than ``max_back``.
    """
    ll = stage_log_likelihood(g, y)
    if previous is not None:
        k = np.arange(ll.shape[1])
        prev = np.asarray(previous)[:, None]
        ll = np.where((prev < 0) | (k >= prev - max_back), ll, -np.inf)
    return np.argmax(ll, axis=1)
