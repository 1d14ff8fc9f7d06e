"""Peg and hole geometry: how far a peg pose penetrates the hole part.

The hole part is a block whose top face is the plane ``z = 0`` of the hole frame H,
with a blind cylindrical bore of radius ``hole_radius_m`` and depth ``depth_m``
about the z axis. The peg is a cylinder of radius ``peg_radius_m`` and length
``peg_length_m`` whose tip face is centred at the peg-frame origin and whose body
extends along ``-z_P``.
"""

from __future__ import annotations

import numpy as np

from peginhole.config import PartsParams


def peg_surface_points(parts: PartsParams, n_around: int = 48, n_along: int = 25) -> np.ndarray:
    """Points on the peg's tip face rim, tip face and side, in the peg frame, ``(K, 3)`` m."""
    a = np.linspace(0.0, 2.0 * np.pi, n_around, endpoint=False)
    ring = np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=1) * parts.peg_radius_m
    along = np.linspace(0.0, -parts.peg_length_m, n_along)
    side = (ring[None, :, :] + along[:, None, None] * np.array([0.0, 0.0, 1.0])).reshape(-1, 3)
    face = np.concatenate([ring * f for f in (0.25, 0.5, 0.75)] + [np.zeros((1, 3))])
    return np.concatenate([side, face])


def penetration(R: np.ndarray, p: np.ndarray, parts: PartsParams) -> np.ndarray:
    """Deepest penetration of the peg into the hole part's solid, per pose, ``(N,)`` m.

    The solid is ``{z < 0}`` minus the bore ``{r < R_h, z > -depth}``. A peg point
    inside it penetrates by its distance to the nearest free space: up through the top
    face (``-z``) or into the bore (``sqrt(max(r - R_h, 0)² + max(-depth - z, 0)²)``).
    Zero means the pose is geometrically admissible (checked on the sample points of
    :func:`peg_surface_points`).

    Parameters
    ----------
    R : (N, 3, 3) peg rotation in H.
    p : (N, 3) peg tip in H, m.
    """
    pts = np.einsum("nij,kj->nki", R, peg_surface_points(parts)) + p[:, None, :]
    z = pts[..., 2]
    radial = np.maximum(np.hypot(pts[..., 0], pts[..., 1]) - parts.hole_radius_m, 0.0)
    bottom = np.maximum(-parts.depth_m - z, 0.0)
    to_bore = np.hypot(radial, bottom)
    depth = np.where(z < 0.0, np.minimum(-z, to_bore), 0.0)
    return depth.max(axis=1)
