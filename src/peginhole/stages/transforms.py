"""Stage ``transforms``: per-frame rigid poses of peg and hole, and their relative pose.

For each raw demonstration: fit both bodies per frame from their visible markers
(rejecting outlying markers), take the peg pose in the hole frame, interpolate
short gaps (positions linearly, rotations by slerp), drop or split at long ones,
low-pass filter on SE(3), and write ``poses.parquet`` with a ``report.json`` that
logs what happened to every demonstration.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pandas as pd

from peginhole import schemas
from peginhole.artifacts import atomic_files, write_table
from peginhole.config import Params, TransformsParams
from peginhole.demos.raw_io import RIGID_BODIES_FILE, RawDemo, list_raw_demos, read_raw_demo
from peginhole.demos.rigid_bodies import RigidBody, read_rigid_bodies
from peginhole.errors import InputError
from peginhole.maths import se3
from peginhole.maths.gaps import segments_between_long_gaps
from peginhole.maths.rigid_fit import fit_rigid_with_rejection, temporal_outliers

log = logging.getLogger(__name__)

POSES_FILE = "poses.parquet"
REPORT_FILE = "report.json"
MIN_DEMOS = 2


class PoseSegment(NamedTuple):
    """A gap-free, smoothed stretch of one demonstration.

    name : demonstration id (``demo_003``, or ``demo_003.1`` for the 2nd split piece).
    frame : (F,) raw frame indices; time : (F,) s.
    R, p : (F, 3, 3), (F, 3) peg pose in the hole frame, m.
    residual_peg, residual_hole : (F,) RMS marker fit residual, m (NaN where interpolated).
    interpolated : (F,) bool.
    """

    name: str
    frame: np.ndarray
    time: np.ndarray
    R: np.ndarray
    p: np.ndarray
    residual_peg: np.ndarray
    residual_hole: np.ndarray
    interpolated: np.ndarray


def relative_poses(
    raw: RawDemo, bodies: dict[str, RigidBody], cfg: TransformsParams
) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray], dict[str, int]]:
    """Fit both bodies per frame; return the peg pose in the hole frame.

    Returns ``R (F, 3, 3)``, ``p (F, 3)`` (NaN on invalid frames), ``valid (F,)``,
    the residuals per body ``(F,)`` and counts of rejected marker readings per body
    (jumps in time, then outliers of the fit).
    """
    fits, rejected = {}, {}
    for name, body in bodies.items():
        observed = raw.markers[name].copy()
        seen = np.all(np.isfinite(observed), axis=2)
        observed[temporal_outliers(observed, cfg.jump_half_window, cfg.jump_threshold_m)] = np.nan
        fit = fit_rigid_with_rejection(body.points, observed, cfg.outlier_threshold_m,
                                       cfg.min_rank_ratio)
        fits[name] = fit
        rejected[name] = int((seen & ~fit.used).sum())
    peg, hole = fits["peg"], fits["hole"]
    R_HW, p_HW = se3.invert(hole.R, hole.p)
    R, p = se3.compose(R_HW, p_HW, peg.R, peg.p)
    valid = peg.valid & hole.valid
    return R, p, valid, {n: f.residual for n, f in fits.items()}, rejected


def segments_from_raw(
    raw: RawDemo, bodies: dict[str, RigidBody], cfg: TransformsParams
) -> tuple[list[PoseSegment], dict[str, Any]]:
    """Turn one raw demonstration into pose segments and a log entry (see module doc)."""
    R, p, valid, residual, rejected = relative_poses(raw, bodies, cfg)
    rate = 1.0 / float(np.median(np.diff(raw.time)))
    window = round(cfg.smoothing_window_s * rate)
    spans = segments_between_long_gaps(valid, cfg.max_gap_frames)
    entry: dict[str, Any] = {
        "frames": len(raw.time),
        "invalid_frames": int((~valid).sum()),
        "rejected_marker_readings": rejected,
        "residual_peg_median_m": float(np.nanmedian(residual["peg"])) if valid.any() else None,
        "residual_hole_median_m": float(np.nanmedian(residual["hole"])) if valid.any() else None,
    }
    long_gaps = len(spans) - 1
    if not spans:
        entry.update(status="dropped", reason="no frame with 3 or more markers on both parts")
        return [], entry
    if long_gaps and cfg.long_gap == "drop":
        entry.update(status="dropped",
                     reason=f"{long_gaps} gap(s) longer than max_gap_frames={cfg.max_gap_frames}")
        return [], entry
    segments, notes = [], []
    for k, (a, b) in enumerate(spans):
        if b - a < cfg.min_segment_frames:
            notes.append(f"piece {k} ({b - a} frames) shorter than min_segment_frames")
            continue
        name = raw.name if len(spans) == 1 else f"{raw.name}.{k}"
        segments.append(_fill_and_smooth(name, raw.time[a:b], np.arange(a, b), R[a:b], p[a:b],
                                         valid[a:b], residual, window))
    interpolated = sum(int(s.interpolated.sum()) for s in segments)
    entry.update(interpolated_frames=interpolated,
                 trimmed_frames=int(len(raw.time) - sum(b - a for a, b in spans)))
    if not segments:
        entry.update(status="dropped", reason="; ".join(notes))
    elif long_gaps:
        entry.update(status="split", pieces=[s.name for s in segments], notes=notes)
    else:
        entry.update(status="kept")
    return segments, entry


def _fill_and_smooth(name: str, time: np.ndarray, frame: np.ndarray, R: np.ndarray,
                     p: np.ndarray, valid: np.ndarray, residual: dict[str, np.ndarray],
                     window: int) -> PoseSegment:
    R, p = R.copy(), p.copy()
    gap = ~valid
    if gap.any():
        R[gap], p[gap] = se3.interpolate_poses(time[valid], R[valid], p[valid], time[gap])
    R, p = se3.smooth_poses(R, p, window)
    res = {n: np.where(valid, r[frame], np.nan) for n, r in residual.items()}
    return PoseSegment(name, frame, time, R, p, res["peg"], res["hole"], gap)


def segment_table(seg: PoseSegment) -> pd.DataFrame:
    """One segment as rows of the ``poses.parquet`` schema."""
    R_rel, p_rel = se3.invert(seg.R, seg.p)
    data = np.column_stack([seg.p, se3.matrix_to_quat(seg.R), p_rel, se3.matrix_to_quat(R_rel)])
    df = pd.DataFrame(data, columns=[*schemas.PEG_POSE, *schemas.REL_POSE])
    df.insert(0, "time", seg.time)
    df.insert(0, "frame", seg.frame)
    df.insert(0, "demo", seg.name)
    df["residual_peg_m"] = seg.residual_peg
    df["residual_hole_m"] = seg.residual_hole
    df["interpolated"] = seg.interpolated
    return df


def run_transforms(params: Params, raw_dir: Path, out: Path) -> None:
    """Fit every raw demonstration of ``raw_dir``; write ``out/poses.parquet`` and the log."""
    bodies = read_rigid_bodies(raw_dir / RIGID_BODIES_FILE, params.transforms.min_rank_ratio)
    tables, report = [], {}
    for path in list_raw_demos(raw_dir):
        raw = read_raw_demo(path, bodies)
        segments, entry = segments_from_raw(raw, bodies, params.transforms)
        if entry["status"] != "kept":
            log.warning("transforms: %s %s: %s", raw.name, entry["status"],
                        entry.get("reason") or entry.get("pieces"))
        report[raw.name] = entry
        tables.extend(segment_table(s) for s in segments)
    if len(tables) < MIN_DEMOS:
        reasons = "; ".join(f"{k}: {v.get('reason')}" for k, v in report.items()
                            if v["status"] == "dropped")
        raise InputError(raw_dir, "demonstrations",
                         f"at least {MIN_DEMOS} usable demonstrations",
                         f"{len(tables)} ({reasons})")
    with atomic_files(out) as tmp:
        write_table(pd.concat(tables, ignore_index=True), tmp / POSES_FILE)
        (tmp / REPORT_FILE).write_text(json.dumps(report, indent=2) + "\n")
    log.info("transforms: %d pose sequences from %d recordings", len(tables), len(report))

