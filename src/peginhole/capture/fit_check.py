"""The project's rigid-body fit checked against the poses Motive exports.

For one rigid body of a Motive CSV: the body-frame layout of its markers is estimated
from Motive's own pose and its ``Rigid Body Marker`` columns (per marker, the median
over frames of ``R^T (o - p)``), every frame is fitted with
:func:`peginhole.maths.rigid_fit.fit_rigid_with_rejection`, and the fitted pose is
compared with Motive's, pose against pose in the capture frame. Because the layout is
expressed in Motive's body frame, the fit's body frame is Motive's (its pivot and
orientation), so no offset between the two needs estimating.

Two sets of observations can be fitted:

* ``"measured"``: the reconstructed ``Marker`` columns, each matched to the nearest
  rigid-body marker (median distance) — what the pipeline would see;
* ``"rigid_body"``: the ``Rigid Body Marker`` columns themselves, which Motive computes
  from its pose, so the fit must return that pose to the file's rounding (a check of
  the quaternion convention and of the fit).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from peginhole.capture.motive import MARKER_TYPES, read_motive, rigid_body_poses
from peginhole.errors import InputError
from peginhole.maths.rigid_fit import fit_rigid_with_rejection

MATCH_DISTANCE_M = 0.01
"""A measured marker farther than this (median) from every rigid-body marker is not one."""
MATCH_FRAMES = 2000


@dataclass(frozen=True)
class RigidFitCheck:
    """Per-frame difference between the project's fit and Motive's pose.

    Attributes
    ----------
    body : str
        The rigid body's name.
    markers : str
        ``"measured"`` or ``"rigid_body"`` (see the module doc).
    labels : tuple of str, length K
        The capture labels fitted, in the order of ``layout``.
    layout : (K, 3) float64
        Estimated marker coordinates in Motive's body frame, m.
    compared : (F,) bool
        Frames where both Motive's pose and the fit exist.
    position_mm : (F,) float64
        Distance between the fitted and Motive's body origins, mm; NaN where not compared.
    rotation_deg : (F,) float64
        Angle of the rotation between the fitted and Motive's orientations, degrees;
        NaN where not compared.
    residual_mm : (F,) float64
        RMS distance of the fitted markers to the fitted layout, mm.
    """

    body: str
    markers: str
    labels: tuple[str, ...]
    layout: np.ndarray
    compared: np.ndarray
    position_mm: np.ndarray
    rotation_deg: np.ndarray
    residual_mm: np.ndarray

    def summary(self) -> dict[str, float]:
        """RMS and max of the position (mm) and rotation (deg) differences; frame count."""
        p, r = self.position_mm[self.compared], self.rotation_deg[self.compared]
        return {"frames": int(self.compared.sum()),
                "position_rms_mm": float(np.sqrt(np.mean(p**2))),
                "position_max_mm": float(p.max()),
                "rotation_rms_deg": float(np.sqrt(np.mean(r**2))),
                "rotation_max_deg": float(r.max())}


def body_frame_layout(points: np.ndarray, quaternion: np.ndarray,
                      position: np.ndarray) -> np.ndarray:
    """Median body-frame coordinates of markers seen with a known pose.

    Parameters
    ----------
    points : (F, K, 3) marker positions, m, NaN where unseen.
    quaternion : (F, 4) body orientation (x, y, z, w), NaN where unknown.
    position : (F, 3) body origin, m, NaN where unknown.

    Returns
    -------
    (K, 3) marker coordinates in the body frame, m (NaN for a marker never seen with a
    pose).
    """
    ok = np.all(np.isfinite(quaternion), axis=1) & np.all(np.isfinite(position), axis=1)
    R = Rotation.from_quat(quaternion[ok]).as_matrix()  # (G, 3, 3)
    body = np.einsum("gji,gkj->gki", R, points[ok] - position[ok, None, :])  # R^T (o - p)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # markers never seen
        return np.nanmedian(body, axis=0)


def _match_measured(path: Path, labels: list[str], points: np.ndarray,
                    rb_points: np.ndarray, rb_labels: list[str]) -> list[int]:
    """Index (into ``labels``) of the measured marker nearest each rigid-body marker.

    Distances are medians over at most :data:`MATCH_FRAMES` frames spread over the take.
    """
    frames = np.unique(np.linspace(0, len(points) - 1, MATCH_FRAMES).astype(int))
    pts, rb = points[frames], rb_points[frames]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        dist = np.stack([np.nanmedian(np.linalg.norm(pts - rb[:, k:k + 1, :], axis=-1), axis=0)
                         for k in range(rb.shape[1])], axis=1)  # (M, K)
    dist = np.where(np.isnan(dist), np.inf, dist)
    picks = [int(np.argmin(dist[:, k])) for k in range(len(rb_labels))]
    for k, i in enumerate(picks):
        if dist[i, k] > MATCH_DISTANCE_M or picks.count(i) > 1:
            raise InputError(path, f"markers of {rb_labels[k]!r}",
                             f"one Marker column within {MATCH_DISTANCE_M * 1e3:g} mm of it",
                             f"{labels[i]!r} at {dist[i, k] * 1e3:.3g} mm"
                             + (", nearest to another rigid-body marker too"
                                if picks.count(i) > 1 else ""))
    return picks


def check_rigid_fit(path: Path, body: str | None = None, markers: str = "measured",
                    outlier_threshold_m: float = 0.002) -> RigidFitCheck:
    """Fit a Motive rigid body with the project's fit and compare with Motive's pose.

    Parameters
    ----------
    path : a Motive CSV export with a rigid body and its ``Rigid Body Marker`` columns.
    body : the rigid body's name; None when the file has exactly one.
    markers : ``"measured"`` or ``"rigid_body"`` (see the module doc).
    outlier_threshold_m : the fit's outlier distance, m (``transforms.outlier_threshold_m``).

    Raises
    ------
    InputError
        No such body, fewer than 3 rigid-body markers, or a rigid-body marker without
        a measured marker near it.
    """
    path = Path(path)
    if markers not in ("measured", "rigid_body"):
        raise ValueError(f"markers must be 'measured' or 'rigid_body', not {markers!r}")
    tracks = rigid_body_poses(path)
    if body is None and len(tracks) != 1:
        raise InputError(path, "rigid bodies", "exactly one rigid body (or name one)",
                         repr(list(tracks)))
    name = body if body is not None else next(iter(tracks))
    if name not in tracks:
        raise InputError(path, "rigid bodies", f"a rigid body {name!r}", repr(list(tracks)))
    track = tracks[name]
    if len(track.marker_labels) < 3:
        raise InputError(path, f"Rigid Body Marker columns of {name!r}", "at least 3",
                         str(len(track.marker_labels)))
    capture = read_motive(path)
    index = {lab: i for i, lab in enumerate(capture.labels)}
    rb_points = capture.points[:, [index[lab] for lab in track.marker_labels], :]
    layout = body_frame_layout(rb_points, track.quaternion, track.position)
    if markers == "rigid_body":
        labels, observed = list(track.marker_labels), rb_points
    else:
        prefix = MARKER_TYPES["Rigid Body Marker"]
        measured = [lab for lab in capture.labels if not lab.startswith(prefix)]
        pts = capture.points[:, [index[lab] for lab in measured], :]
        picks = _match_measured(path, measured, pts, rb_points, list(track.marker_labels))
        labels, observed = [measured[i] for i in picks], pts[:, picks, :]
    fit = fit_rigid_with_rejection(layout, observed, outlier_threshold_m)
    has_pose = (np.all(np.isfinite(track.quaternion), axis=1)
                & np.all(np.isfinite(track.position), axis=1))
    compared = fit.valid & has_pose
    position = np.full(len(compared), np.nan)
    rotation = np.full(len(compared), np.nan)
    position[compared] = 1e3 * np.linalg.norm(fit.p[compared] - track.position[compared], axis=1)
    R_motive = Rotation.from_quat(track.quaternion[compared])
    rotation[compared] = np.degrees((R_motive.inv() * Rotation.from_matrix(
        fit.R[compared])).magnitude())
    return RigidFitCheck(name, markers, tuple(labels), layout, compared, position, rotation,
                         1e3 * fit.residual)
