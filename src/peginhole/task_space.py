"""Peg poses in the hole frame H and the seeded sampler of initial states (docs/method.md).

A peg pose is the peg frame P (origin at the tip-face centre, z towards the tip) in
H (origin at the mouth centre, z out of the hole). The nominal aligned orientation
is ``R0 = diag(1, -1, -1)``; a pose is built as ``R = Rot(u, tilt) @ R0 @ Rz(spin)``
with ``u = [cos a, sin a, 0]`` the horizontal tilt axis, so ``tilt`` is exactly the
angle between the peg axis and the hole axis.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.spatial.transform import Rotation

from peginhole.config import TaskSpaceParams
from peginhole.maths import se3
from peginhole.maths.features import R_ALIGNED

__all__ = ["R_ALIGNED", "PegPoseParams", "peg_pose", "policy_state", "sample_task_space",
           "tilt_of"]


class PegPoseParams(NamedTuple):
    """Task-space coordinates of N peg poses, each ``(N,)``.

    offset_m, offset_azimuth_rad : lateral tip offset from the hole axis, polar form.
    height_m : tip height above the mouth (negative inside the hole).
    tilt_rad, tilt_azimuth_rad : tilt magnitude and the azimuth of its horizontal axis.
    spin_rad : rotation of the peg about its own axis.
    """

    offset_m: np.ndarray
    offset_azimuth_rad: np.ndarray
    height_m: np.ndarray
    tilt_rad: np.ndarray
    tilt_azimuth_rad: np.ndarray
    spin_rad: np.ndarray


def peg_pose(q: PegPoseParams) -> tuple[np.ndarray, np.ndarray]:
    """Peg poses in H from task-space coordinates: ``R (N, 3, 3)``, tip ``p (N, 3)`` in m."""
    offset, az, h, tilt, tilt_az, spin = (np.atleast_1d(np.asarray(v, float)) for v in q)
    axis = np.stack([np.cos(tilt_az), np.sin(tilt_az), np.zeros_like(tilt_az)], axis=-1)
    R_tilt = Rotation.from_rotvec(axis * tilt[:, None]).as_matrix()
    R_spin = Rotation.from_rotvec(np.stack([0 * spin, 0 * spin, spin], axis=-1)).as_matrix()
    R = R_tilt @ R_ALIGNED @ R_spin
    p = np.stack([offset * np.cos(az), offset * np.sin(az), h], axis=-1)
    return R, p


def sample_task_space(rng: np.random.Generator, n: int, space: TaskSpaceParams) -> PegPoseParams:
    """Draw ``n`` initial states uniformly over the task space of ``space``."""
    two_pi = 2.0 * np.pi
    return PegPoseParams(
        offset_m=rng.uniform(space.offset_min_m, space.offset_max_m, n),
        offset_azimuth_rad=rng.uniform(0.0, two_pi, n),
        height_m=rng.uniform(space.height_min_m, space.height_max_m, n),
        tilt_rad=rng.uniform(0.0, space.tilt_max_rad, n),
        tilt_azimuth_rad=rng.uniform(0.0, two_pi, n),
        spin_rad=rng.uniform(0.0, two_pi, n),
    )


def policy_state(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Policy state of Eq. 12: ``(N, 7)`` = tip position (m) and canonical quaternion."""
    return np.concatenate([p, se3.matrix_to_quat(R)], axis=-1)


def tilt_of(R: np.ndarray) -> np.ndarray:
    """Angle (rad) between the peg axis ``R[:, :, 2]`` and the hole's ``-z``, ``(N,)``."""
    return np.arccos(np.clip(-R[..., 2, 2], -1.0, 1.0))
