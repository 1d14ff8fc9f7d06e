"""Geometric features (Eqs. 2-8, docs/method.md): round trip, oracles, singular sets."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from peginhole.maths import se3
from peginhole.maths.features import (
    GeometricFeatures,
    cartesian_features,
    geometric_features,
    inverse_geometric_features,
)
from peginhole.task_space import R_ALIGNED, PegPoseParams, peg_pose


def _relative(R_peg, p_peg):
    """Hole in the peg frame from the peg in the hole frame (Eq. 1)."""
    return se3.invert(R_peg, p_peg)


def test_round_trip_on_10000_random_poses():
    rng = np.random.default_rng(0)
    R = Rotation.random(10_000, random_state=1).as_matrix()
    p = rng.normal(scale=0.02, size=(10_000, 3))
    R2, p2 = inverse_geometric_features(geometric_features(R, p))
    assert np.abs(R2 - R).max() < 1e-9
    assert np.abs(p2 - p).max() < 1e-9


def test_aligned_inserted_pose():
    R, p = _relative(R_ALIGNED[None], np.array([[0.0, 0.0, -0.012]]))
    np.testing.assert_allclose(R[0], np.diag([1.0, -1.0, -1.0]), atol=1e-15)
    np.testing.assert_allclose(p[0], [0.0, 0.0, -0.012], atol=1e-15)
    f = geometric_features(R, p)
    assert f.x[0] == 0.0
    assert f.beta[0] == pytest.approx(0.0, abs=1e-15)
    assert f.z[0] == pytest.approx(-0.012)


def test_features_match_scipy_constructed_poses():
    """x, z, β, φ against poses built with scipy for known offsets, heights and tilts."""
    rng = np.random.default_rng(3)
    n = 500
    offset = rng.uniform(0, 0.015, n)
    az = rng.uniform(0, 2 * np.pi, n)
    height = rng.uniform(-0.012, 0.03, n)
    tilt = rng.uniform(0, np.radians(30), n)
    tilt_az = rng.uniform(0, 2 * np.pi, n)
    spin = rng.uniform(0, 2 * np.pi, n)
    # peg in hole frame, built independently of peginhole.task_space
    axis = np.stack([np.cos(tilt_az), np.sin(tilt_az), 0 * tilt_az], 1)
    rot = (Rotation.from_rotvec(axis * tilt[:, None]) * Rotation.from_euler("x", np.pi)
           * Rotation.from_euler("z", spin[:, None]))
    tip = np.stack([offset * np.cos(az), offset * np.sin(az), height], 1)
    f = geometric_features(*_relative(rot.as_matrix(), tip))
    # β: angle between the peg axis and the hole's -z
    peg_axis = rot.apply([0.0, 0.0, 1.0])
    np.testing.assert_allclose(f.beta, np.arccos(np.clip(-peg_axis[:, 2], -1, 1)), atol=1e-7)
    # the mouth centre in the peg frame
    mouth = rot.inv().apply(-tip)
    np.testing.assert_allclose(f.x, np.hypot(mouth[:, 0], mouth[:, 1]), atol=1e-15)
    np.testing.assert_allclose(f.z, mouth[:, 2], atol=1e-15)
    np.testing.assert_allclose(np.cos(f.phi), mouth[:, 0] / f.x, atol=1e-9)
    np.testing.assert_allclose(np.sin(f.phi), mouth[:, 1] / f.x, atol=1e-9)
    # with no tilt, x is the lateral offset and z the height
    level = geometric_features(*_relative(
        (Rotation.from_euler("x", np.pi) * Rotation.from_euler("z", spin[:, None])).as_matrix(),
        tip))
    np.testing.assert_allclose(level.x, offset, atol=1e-15)
    np.testing.assert_allclose(level.z, height, atol=1e-15)


def test_tilt_axis_and_alpha_oracle():
    """n'_x of Eq. 8 is unit(e_z × n_z); α, s are its angle and side relative to t."""
    R = Rotation.random(2000, random_state=5).as_matrix()
    p = np.random.default_rng(5).normal(scale=0.01, size=(2000, 3))
    f = geometric_features(R, p)
    n_x_prime = np.cos(f.theta)[:, None] * R[:, :, 0] - np.sin(f.theta)[:, None] * R[:, :, 1]
    axis = np.cross([0.0, 0.0, 1.0], R[:, :, 2])
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    np.testing.assert_allclose(n_x_prime, axis, atol=1e-12)
    t = np.stack([-np.sin(f.phi), np.cos(f.phi), 0 * f.phi], 1)
    np.testing.assert_allclose(f.alpha, np.arccos(np.clip(np.sum(axis * t, 1), -1, 1)),
                               atol=1e-6)
    np.testing.assert_array_equal(f.handedness, np.where(np.cross(t, axis)[:, 2] < 0, -1.0, 1.0))


def _peg_poses(**kw):
    n = len(next(iter(kw.values())))
    base = {k: np.zeros(n) for k in PegPoseParams._fields}
    base.update(kw)
    return peg_pose(PegPoseParams(**base))


@pytest.mark.parametrize("singular", ["offset", "tilt"])
def test_singular_sets_are_finite_and_continuous(singular):
    eps = np.concatenate([[0.0], 10.0 ** -np.arange(15, 2, -1)])
    n = len(eps)
    kw = {"offset_m": np.full(n, 0.004), "offset_azimuth_rad": np.full(n, 0.7),
          "height_m": np.full(n, 0.003), "tilt_rad": np.full(n, 0.05),
          "tilt_azimuth_rad": np.full(n, -1.2), "spin_rad": np.full(n, 2.0)}
    kw["offset_m" if singular == "offset" else "tilt_rad"] = eps
    if singular == "offset":
        kw["height_m"] = np.zeros(n)  # tip in the mouth plane: x is proportional to the offset
    R, p = _relative(*_peg_poses(**kw))
    f = geometric_features(R, p)
    assert np.all(np.isfinite(f.as_array()))
    if singular == "offset":
        assert f.x[0] == 0.0
        assert f.phi[0] == 0.0
    else:
        assert f.beta[0] == 0.0
        assert f.theta[0] == 0.0
    R2, p2 = inverse_geometric_features(f)
    assert np.abs(R2 - R).max() < 1e-9
    assert np.abs(p2 - p).max() < 1e-9
    # continuity: the pose the features describe tends to the singular pose
    dist = np.abs(R2 - R2[0]).reshape(n, -1).max(1) + np.abs(p2 - p2[0]).max(1)
    assert np.all(dist[1:] <= 10 * eps[1:] + 1e-12)
    # and the continuous features do too
    for name in ("x", "z", "beta"):
        values = getattr(f, name)
        assert np.all(np.abs(values[1:] - values[0]) <= 10 * eps[1:] + 1e-12), name


def test_inverse_is_smooth_in_the_features():
    """Small feature changes give small pose changes, also at the singular values."""
    f = GeometricFeatures(*(np.array([v]) for v in (0.0, 0.002, 0.3, 0.0, 1.0, -0.5, 1.0)))
    R0, p0 = inverse_geometric_features(f)
    for k in range(7):
        bumped = f.as_array().copy()
        bumped[0, k] += 1e-7
        R1, p1 = inverse_geometric_features(GeometricFeatures.from_array(bumped))
        assert np.abs(R1 - R0).max() < 1e-6
        assert np.abs(p1 - p0).max() < 1e-6


def test_inverse_features_stay_finite_anywhere():
    rng = np.random.default_rng(9)
    a = np.column_stack([rng.uniform(0, 0.02, 100), rng.uniform(-0.02, 0.03, 100),
                         rng.uniform(0, np.pi, 100), rng.uniform(0, np.pi, 100),
                         rng.uniform(-np.pi, np.pi, 100), rng.uniform(-np.pi, np.pi, 100),
                         rng.choice([-1.0, 1.0], 100)])
    R, p = inverse_geometric_features(GeometricFeatures.from_array(a))
    np.testing.assert_allclose(R @ np.swapaxes(R, 1, 2), np.broadcast_to(np.eye(3), R.shape),
                               atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
    np.testing.assert_allclose(geometric_features(R, p).as_array()[:, :4], a[:, :4], atol=1e-9)


def test_cartesian_rotation_vectors_are_unwrapped_across_pi():
    """Aligned pegs sit at a rotation angle of π; the features must not flip sign there."""
    wobble = np.radians(0.5) * np.sin(np.linspace(0, 6 * np.pi, 200))
    R, p = _peg_poses(tilt_rad=np.abs(wobble), tilt_azimuth_rad=np.where(wobble < 0, np.pi, 0),
                      spin_rad=np.full(200, 0.3), height_m=np.linspace(0.01, -0.01, 200))
    c = cartesian_features(R, p, "absolute")
    assert np.abs(np.diff(c[:, 3:], axis=0)).max() < 0.01
    np.testing.assert_allclose(Rotation.from_rotvec(c[:, 3:]).as_matrix(), R, atol=1e-12)
    np.testing.assert_allclose(c[:, :3], p)
    naive = Rotation.from_matrix(R).as_rotvec()
    assert np.abs(np.diff(naive, axis=0)).max() > 1.0  # what the unwrapping prevents


def test_relative_rotation_encoding_puts_tilt_near_zero():
    """``log(R0^T R)``: an aligned peg is a pure spin; tilt lives in (rx, ry), continuous."""
    wobble = np.radians(0.5) * np.sin(np.linspace(0, 6 * np.pi, 200))
    R, p = _peg_poses(tilt_rad=np.abs(wobble), tilt_azimuth_rad=np.where(wobble < 0, np.pi, 0),
                      spin_rad=np.full(200, 0.3), height_m=np.linspace(0.01, -0.01, 200))
    c = cartesian_features(R, p)  # relative, the default
    np.testing.assert_allclose(R_ALIGNED @ Rotation.from_rotvec(c[:, 3:]).as_matrix(), R,
                               atol=1e-12)
    assert np.abs(np.diff(c[:, 3:], axis=0)).max() < 0.001
    np.testing.assert_allclose(np.hypot(c[:, 3], c[:, 4]), np.abs(wobble), atol=1e-3)
    np.testing.assert_allclose(c[:, 5], 0.3, atol=1e-3)  # the spin
    with pytest.raises(ValueError, match="encoding: expected one of"):
        cartesian_features(R, p, "quaternion")
