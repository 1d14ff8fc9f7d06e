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

    A point of the peg below the top face (``z < 0``) penetrates by how far it lies
    outside the bore radially, or below the bore's bottom. Points above the top face
    never penetrate. Zero means the pose is geometrically admissible (checked on the
    sample points of :func:`peg_surface_points`).

    Parameters
    ----------
    R : (N, 3, 3) peg rotation in H.
    p : (N, 3) peg tip in H, m.
    """
    pts = np.einsum("nij,kj->nki", R, peg_surface_points(parts)) + p[:, None, :]
    below = pts[..., 2] < 0.0
    radial = np.hypot(pts[..., 0], pts[..., 1]) - parts.hole_radius_m
    bottom = -parts.depth_m - pts[..., 2]
    depth = np.where(below, np.maximum(np.maximum(radial, bottom), 0.0), 0.0)
    return depth.max(axis=1)
