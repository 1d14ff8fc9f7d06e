"""Least-squares rigid-body fit of marker sets (Kabsch/Umeyama without scale).

Vectorised over frames: each frame has its own set of visible markers, expressed as
a boolean mask, and all frames are fitted in one batched SVD.
"""

from __future__ import annotations

import warnings
from typing import NamedTuple

import numpy as np

MIN_MARKERS = 3


class RigidFit(NamedTuple):
    """Per-frame result of :func:`fit_rigid_with_rejection`.

    R : (F, 3, 3) body rotation in the capture frame (NaN where ``valid`` is False).
    p : (F, 3) body origin in the capture frame, m (NaN where ``valid`` is False).
    residual : (F,) RMS distance of the used markers to the fitted layout, m.
    used : (F, M) markers used in the final fit.
    valid : (F,) at least :data:`MIN_MARKERS` non-collinear markers were used.
    """

    R: np.ndarray
    p: np.ndarray
    residual: np.ndarray
    used: np.ndarray
    valid: np.ndarray


def layout_rank_ratio(body_points: np.ndarray) -> float:
    """Second over first singular value of a centred marker layout ``(M, 3)``.

    Close to 0 for collinear (degenerate) layouts, of order 1 for well-spread ones.
    """
    centred = body_points - body_points.mean(axis=0)
    s = np.linalg.svd(centred, compute_uv=False)
    return float(s[1] / s[0]) if s[0] > 0 else 0.0


def fit_rigid(
    body_points: np.ndarray, observed: np.ndarray, weights: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Weighted least-squares rigid transform per frame.

    Minimises ``Σ_m w_fm |R_f b_m + p_f - o_fm|²`` over rotations ``R_f`` and
    translations ``p_f`` (Kabsch 1976, with the reflection fix of Umeyama 1991).

    Parameters
    ----------
    body_points : (M, 3) marker coordinates in the body frame, m.
    observed : (F, M, 3) observed marker positions in the capture frame, m; entries
        with zero weight are ignored (they may be NaN).
    weights : (F, M) non-negative weights; zero for markers not seen.

    Returns
    -------
    R : (F, 3, 3), p : (F, 3), and the weighted RMS residual (F,) in m. Frames whose
    weights sum to zero return NaN.
    """
    w = np.asarray(weights, dtype=float)
    obs = np.where(w[..., None] > 0, np.nan_to_num(observed), 0.0)
    wsum = w.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        b_mean = (w @ body_points) / wsum[:, None]  # (F, 3)
        o_mean = np.einsum("fm,fmd->fd", w, obs) / wsum[:, None]
    b_c = body_points[None, :, :] - b_mean[:, None, :]
    o_c = obs - o_mean[:, None, :]
    H = np.einsum("fm,fmi,fmj->fij", w, b_c, o_c)  # (F, 3, 3) cross-covariance
    H = np.nan_to_num(H)
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(np.swapaxes(Vt, 1, 2) @ np.swapaxes(U, 1, 2)))
    d = np.where(d == 0, 1.0, d)
    D = np.zeros_like(H)
    D[:, 0, 0] = 1.0
    D[:, 1, 1] = 1.0
    D[:, 2, 2] = d
    R = np.swapaxes(Vt, 1, 2) @ D @ np.swapaxes(U, 1, 2)
    p = o_mean - np.einsum("fij,fj->fi", R, b_mean)
    fitted = np.einsum("fij,mj->fmi", R, body_points) + p[:, None, :]
    err2 = np.sum((fitted - obs) ** 2, axis=2)
    with np.errstate(invalid="ignore", divide="ignore"):
        residual = np.sqrt(np.sum(w * err2, axis=1) / wsum)
    bad = wsum <= 0
    R[bad] = np.nan
    p[bad] = np.nan
    residual[bad] = np.nan
    return R, p, residual


def _frames_with_spread(body_points: np.ndarray, used: np.ndarray, min_ratio: float) -> np.ndarray:
    """Frames whose used markers number >= 3 and are not collinear, (F,) bool."""
    enough = used.sum(axis=1) >= MIN_MARKERS
    ratios = {}
    out = np.zeros(len(used), dtype=bool)
    for f in np.flatnonzero(enough):
        key = used[f].tobytes()
        if key not in ratios:
            ratios[key] = layout_rank_ratio(body_points[used[f]])
        out[f] = ratios[key] >= min_ratio
    return out


def _max_distance(body_points: np.ndarray, observed: np.ndarray, used: np.ndarray) -> np.ndarray:
    """Fit with the ``used (F, M)`` markers; distance of each marker to the fit, ``(F, M)``.

    Unused markers get -1.
    """
    R, p, _ = fit_rigid(body_points, observed, used.astype(float))
    fitted = np.einsum("fij,mj->fmi", R, body_points) + p[:, None, :]
    return np.where(used, np.linalg.norm(np.nan_to_num(fitted - observed), axis=2), -1.0)


def fit_rigid_with_rejection(
    body_points: np.ndarray,
    observed: np.ndarray,
    outlier_threshold: float,
    min_rank_ratio: float = 0.05,
    ambiguity_ratio: float = 2.0,
) -> RigidFit:
    """Fit each frame from its visible markers, rejecting outlying markers.

    A marker is visible where all three of its coordinates are finite. While some
    marker of a frame lies farther than ``outlier_threshold`` from the fit, every
    visible marker is tried as the culprit (leave-one-out): the frame is refitted
    without it and the largest distance among the rest is taken. The culprit is
    dropped when the rest then fits within the threshold and no other candidate
    comes within ``ambiguity_ratio`` of it; otherwise the frame becomes a gap.
    For four coplanar markers (a square, as in the paper) a marker displaced out of
    the plane leaves every three-marker subset nearly consistent, and dropping the
    wrong one would give a confident wrong pose. Frames left with fewer than three
    markers, or collinear ones, are gaps too.

    Parameters
    ----------
    body_points : (M, 3) marker layout in the body frame, m.
    observed : (F, M, 3) marker positions in the capture frame, m, NaN where unseen.
    outlier_threshold : distance, m, beyond which a marker is an outlier.
    min_rank_ratio : used markers with a smaller :func:`layout_rank_ratio` are collinear.
    ambiguity_ratio : how much better the best culprit must explain the frame than the
        runner-up.
    """
    used = np.all(np.isfinite(observed), axis=2)
    n_markers = body_points.shape[0]
    for _ in range(max(0, n_markers - MIN_MARKERS)):
        dist = _max_distance(body_points, observed, used)
        over = (dist.max(axis=1) > outlier_threshold) & (used.sum(axis=1) > MIN_MARKERS)
        if not over.any():
            break
        frames = np.flatnonzero(over)
        rest = np.full((len(frames), n_markers), np.inf)  # worst distance without marker k
        for k in range(n_markers):
            candidate = used[frames, k]
            without = used[frames].copy()
            without[:, k] = False
            rest[:, k] = np.where(candidate, _max_distance(body_points, observed[frames],
                                                           without).max(axis=1), np.inf)
        order = np.argsort(rest, axis=1)
        best = rest[np.arange(len(frames)), order[:, 0]]
        second = rest[np.arange(len(frames)), order[:, 1]]
        clear = (best <= outlier_threshold) & (second >= ambiguity_ratio * best)
        used[frames[clear], order[clear, 0]] = False
        used[frames[~clear]] = False
    dist = _max_distance(body_points, observed, used)
    used[dist.max(axis=1) > outlier_threshold] = False  # three markers that disagree
    valid = _frames_with_spread(body_points, used, min_rank_ratio)
    R, p, residual = fit_rigid(body_points, observed, (used & valid[:, None]).astype(float))
    return RigidFit(R, p, residual, used & valid[:, None], valid)


def temporal_outliers(observed: np.ndarray, half_window: int, threshold: float) -> np.ndarray:
    """Marker readings that jump away from their neighbours in time, ``(F, M)`` bool.

    A reading is an outlier where it lies farther than ``threshold`` (m) from the
    per-coordinate median of the same marker over ``±half_window`` frames (unseen
    frames ignored). Motion capture ghosts and label swaps last a frame or a few; a
    hand moves well under a millimetre per frame at 120 Hz.

    Parameters
    ----------
    observed : (F, M, 3) marker positions, m, NaN where unseen.
    """
    w = 2 * half_window + 1
    padded = np.concatenate([np.full((half_window, *observed.shape[1:]), np.nan), observed,
                             np.full((half_window, *observed.shape[1:]), np.nan)])
    windows = np.lib.stride_tricks.sliding_window_view(padded, w, axis=0)  # (F, M, 3, w)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN windows
        median = np.nanmedian(windows, axis=-1)
    dist = np.linalg.norm(observed - median, axis=2)
    return np.nan_to_num(dist, nan=0.0) > threshold
