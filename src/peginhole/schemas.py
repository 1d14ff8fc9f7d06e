"""Column names of the pipeline's tabular artefacts (documented in the README)."""

from __future__ import annotations

from peginhole.maths.features import CARTESIAN_COLUMNS, GEOMETRIC_COLUMNS

KEYS = ("demo", "frame", "time")
PEG_POSE = ("peg_px", "peg_py", "peg_pz", "peg_qx", "peg_qy", "peg_qz", "peg_qw")
REL_POSE = ("rel_px", "rel_py", "rel_pz", "rel_qx", "rel_qy", "rel_qz", "rel_qw")
POSES = (*KEYS, *PEG_POSE, *REL_POSE, "residual_peg_m", "residual_hole_m", "interpolated")
TRUTH = (*KEYS, *PEG_POSE)
GEOMETRIC = (*KEYS, *GEOMETRIC_COLUMNS)
CARTESIAN = (*KEYS, *CARTESIAN_COLUMNS)
BC_STATE = ("s_px", "s_py", "s_pz", "s_qx", "s_qy", "s_qz", "s_qw")
"""BC dataset state columns: the policy state of Eq. 12 (tip m, quaternion x, y, z, w)."""
BC_ACTION = ("a_dpx", "a_dpy", "a_dpz", "a_drx", "a_dry", "a_drz")
"""BC dataset action columns: the increment of Eq. 13 (Δp m, Δr rad)."""
BC_DATASET = ("start_id", "step", "copy", *BC_STATE, *BC_ACTION)
