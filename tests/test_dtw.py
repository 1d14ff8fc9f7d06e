"""DTW against dtaidistance and a plain dynamic-programming oracle; alignment helpers."""

from __future__ import annotations

import numpy as np
import pytest

from peginhole.maths import dtw

dtaidistance = pytest.importorskip("dtaidistance")
from dtaidistance import dtw_ndim  # noqa: E402


def _naive(a, b, metric):
    """Textbook O(nm) DTW with explicit loops: distance and path (diag, up, left ties)."""
    n, m = len(a), len(b)
    D = np.full((n + 1, m + 1), np.inf)
    D[0, 0] = 0.0
    for i in range(1, n + 1):
        for j in range(1, m + 1):
            c = np.linalg.norm(a[i - 1] - b[j - 1])
            c = c if metric == "euclidean" else c * c
            D[i, j] = c + min(D[i - 1, j - 1], D[i - 1, j], D[i, j - 1])
    i, j, path = n, m, [(n - 1, m - 1)]
    while (i, j) != (1, 1):
        options = [(D[i - 1, j - 1], i - 1, j - 1), (D[i - 1, j], i - 1, j),
                   (D[i, j - 1], i, j - 1)]
        _, i, j = min(options, key=lambda o: o[0])
        path.append((i - 1, j - 1))
    total = D[n, m] if metric == "euclidean" else np.sqrt(D[n, m])
    return total, np.array(path[::-1])


def _random_pairs(seed, count=8):
    rng = np.random.default_rng(seed)
    return [(rng.normal(size=(rng.integers(15, 70), 4)), rng.normal(size=(rng.integers(15, 70), 4)))
            for _ in range(count)]


@pytest.mark.parametrize("seed", [0, 1])
def test_against_dtaidistance_squared_euclidean(seed):
    for a, b in _random_pairs(seed):
        ours = dtw.dtw_path(a, b, "sqeuclidean")
        assert ours.distance == pytest.approx(dtw_ndim.distance(a, b, use_c=True), rel=1e-12)
        np.testing.assert_array_equal(ours.path, np.array(dtw_ndim.warping_path(a, b, use_c=True)))


def test_against_dtaidistance_euclidean_distance():
    for a, b in _random_pairs(2):
        oracle = dtw_ndim.distance(a, b, use_c=True, inner_dist="euclidean")
        assert dtw.dtw_distance(a, b, "euclidean") == pytest.approx(oracle, rel=1e-12)


@pytest.mark.parametrize("metric", dtw.METRICS)
def test_against_plain_dynamic_programming(metric):
    for a, b in _random_pairs(3, count=4):
        distance, path = _naive(a, b, metric)
        ours = dtw.dtw_path(a, b, metric)
        assert ours.distance == pytest.approx(distance, rel=1e-12)
        np.testing.assert_array_equal(ours.path, path)


def test_batched_distances_equal_single_pairs_and_are_symmetric():
    pairs = _random_pairs(4, count=20)  # more than one chunk
    batched = dtw.dtw_distances([a for a, _ in pairs], [b for _, b in pairs])
    single = [dtw.dtw_path(a, b).distance for a, b in pairs]
    np.testing.assert_allclose(batched, single, rtol=1e-12)
    seqs = [a for a, _ in pairs[:5]]
    D = dtw.pairwise_distances(seqs)
    np.testing.assert_allclose(D, D.T)
    assert np.all(np.diag(D) == 0)
    assert D[0, 1] == pytest.approx(dtw.dtw_distance(seqs[1], seqs[0]), rel=1e-12)


def test_time_warped_copies_have_zero_distance_and_the_medoid_is_central():
    t = np.linspace(0, 1, 100)
    base = np.column_stack([np.sin(3 * t), t**2])
    slow = np.column_stack([np.interp(np.linspace(0, 1, 160) ** 1.5, t, base[:, k])
                            for k in range(2)])
    assert dtw.dtw_distance(base, base) == 0.0
    assert dtw.dtw_distance(base, slow) < 0.05 * dtw.dtw_distance(base, base[::-1])
    seqs = [base, slow, base + 0.3, base - 0.3]
    assert dtw.medoid(dtw.pairwise_distances(seqs)) in (0, 1)


def test_warp_onto_and_resample():
    values = np.arange(6, dtype=float)[:, None]
    path = np.array([[0, 0], [1, 0], [2, 1], [3, 2], [4, 2], [5, 2]])
    np.testing.assert_allclose(dtw.warp_onto(values, path, 3)[:, 0], [0.5, 2.0, 4.0])
    phase, res = dtw.resample(np.array([[0.0], [2.0], [4.0]]), 5)
    np.testing.assert_allclose(phase, [0, 0.25, 0.5, 0.75, 1.0])
    np.testing.assert_allclose(res[:, 0], [0, 1, 2, 3, 4])


def test_unknown_metric():
    with pytest.raises(ValueError, match="metric: expected one of"):
        dtw.dtw_distance(np.zeros((3, 1)), np.zeros((3, 1)), "manhattan")
