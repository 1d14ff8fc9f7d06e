"""Multi-demonstration DTW alignment (Eq. 9; docs/method.md).

Standardise the features over all frames, take the medoid demonstration by DTW
distance as the reference, warp every demonstration onto the reference's time axis
and resample all of them to ``n_points`` on phase [0, 1].
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from peginhole.maths import dtw


class AlignedSet(NamedTuple):
    """Aligned demonstrations of one representation.

    names : demonstration ids, length N.
    phase : (T,) phases in [0, 1].
    Y : (N, T, D) aligned features, SI units.
    reference : index of the reference (medoid) demonstration.
    center, scale : (D,) the standardisation the DTW distance used.
    distance_dims : (D,) bool, the dimensions in the DTW distance.
    distances : (N, N) pairwise DTW distances.
    paths : per demonstration, the (L, 2) warping path (demo frame, reference frame).
    """

    names: list[str]
    phase: np.ndarray
    Y: np.ndarray
    reference: int
    center: np.ndarray
    scale: np.ndarray
    distance_dims: np.ndarray
    distances: np.ndarray
    paths: list[np.ndarray]


def standardisation(seqs: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Mean and standard deviation ``(D,)`` over all samples (std floored at 1e-12)."""
    allv = np.concatenate(seqs)
    return allv.mean(axis=0), np.maximum(allv.std(axis=0), 1e-12)


def align_demonstrations(
    names: Sequence[str],
    seqs: Sequence[np.ndarray],
    distance_dims: np.ndarray,
    n_points: int,
    metric: str = "euclidean",
) -> AlignedSet:
    """Align demonstrations ``seqs[i] (T_i, D)`` (see module doc).

    Raises
    ------
    ValueError
        With fewer than 2 demonstrations or no dimension in the distance.
    """
    if len(seqs) < 2:
        raise ValueError(f"expected at least 2 demonstrations, found {len(seqs)}")
    distance_dims = np.asarray(distance_dims, bool)
    if not distance_dims.any():
        raise ValueError("expected at least one dimension in the DTW distance")
    center, scale = standardisation(seqs)
    z = [((s - center) / scale)[:, distance_dims] for s in seqs]
    distances = dtw.pairwise_distances(z, metric)
    ref = dtw.medoid(distances)
    m = len(seqs[ref])
    paths, aligned = [], []
    for i, s in enumerate(seqs):
        path = np.column_stack([np.arange(m), np.arange(m)]) if i == ref else dtw.dtw_path(
            z[i], z[ref], metric).path
        paths.append(path)
        phase, values = dtw.resample(dtw.warp_onto(s, path, m), n_points)
        aligned.append(values)
    return AlignedSet(list(names), phase, np.stack(aligned), ref, center, scale, distance_dims,
                      distances, paths)
