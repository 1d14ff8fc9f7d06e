"""Behavioural-cloning datasets of (state, action) pairs, SPEC §2 conventions.

* Knowledge datasets (EXP_1 geometric, EXP_2 Cartesian): seeded task-space start
  states rolled out in closed loop with the knowledge action (perfect tracking, no
  contact), so the states cover the whole approach and insertion, not only the start
  region; each visited state may also get noisy copies, labelled with the knowledge
  action at the copy (DART-style), so the policy learns to recover from small errors.
* The naive dataset (EXP_3): the demonstrations' own states and next-state
  increments at the control rate.

States are the policy state of Eq. 12 (tip position m, quaternion x, y, z, w with
``w >= 0``); actions the increment of Eq. 13 (Δp m, Δr rad), clipped like every
controller's.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation

from peginhole import schemas
from peginhole.config import ControlParams, MethodParams
from peginhole.control.actions import apply_action, clip_action, pose_increment
from peginhole.maths import se3
from peginhole.skill.knowledge import knowledge_action
from peginhole.skill.model import SkillModel
from peginhole.task_space import policy_state

STATE_COLUMNS = ("s_px", "s_py", "s_pz", "s_qx", "s_qy", "s_qz", "s_qw")
ACTION_COLUMNS = ("a_dpx", "a_dpy", "a_dpz", "a_drx", "a_dry", "a_drz")


def knowledge_dataset(
    model: SkillModel, R0: np.ndarray, p0: np.ndarray, method: MethodParams,
    control: ControlParams, max_steps: int, stop_depth: float, noisy_copies: int,
    noise_pos_m: float, noise_rot_rad: float, rng: np.random.Generator,
) -> pd.DataFrame:
    """(state, knowledge action) pairs along closed-loop roll-outs from ``(R0, p0)``.

    Parameters
    ----------
    R0, p0 : (S, 3, 3), (S, 3) start poses of the peg in H.
    max_steps : roll-out length; an episode stops once the tip is below ``stop_depth``
        (m, negative: inside the bore).
    noisy_copies : perturbed copies per visited state, Gaussian with ``noise_pos_m``
        per axis and ``noise_rot_rad`` per rotation-vector component.

    Returns
    -------
    DataFrame with ``start_id, step, copy`` (0 for the visited state), the state and
    the action columns.
    """
    R, p = R0.copy(), p0.copy()
    n = len(p)
    prev = np.full(n, -1)
    active = np.ones(n, bool)
    parts = []
    for step in range(max_steps):
        idx = np.flatnonzero(active)
        if len(idx) == 0:
            break
        ka = knowledge_action(model, R[idx], p[idx], method, control, prev[idx])
        parts.append(_rows(idx, step, 0, R[idx], p[idx], ka.action))
        for c in range(1, noisy_copies + 1):
            Rn = Rotation.from_rotvec(rng.normal(scale=noise_rot_rad, size=(len(idx), 3))
                                      ).as_matrix() @ R[idx]
            pn = p[idx] + rng.normal(scale=noise_pos_m, size=(len(idx), 3))
            kn = knowledge_action(model, Rn, pn, method, control, prev[idx])
            parts.append(_rows(idx, step, c, Rn, pn, kn.action))
        prev[idx] = ka.stage
        R[idx], p[idx] = apply_action(R[idx], p[idx], ka.action)
        active[idx[p[idx, 2] <= stop_depth]] = False
    return pd.concat(parts, ignore_index=True)


def _rows(start: np.ndarray, step: int, copy: int, R: np.ndarray, p: np.ndarray,
          action: np.ndarray) -> pd.DataFrame:
    df = pd.DataFrame(np.hstack([policy_state(R, p), action]),
                      columns=[*STATE_COLUMNS, *ACTION_COLUMNS])
    df.insert(0, "copy", copy)
    df.insert(0, "step", step)
    df.insert(0, "start_id", start)
    return df


def naive_dataset(poses: pd.DataFrame, stride: int, control: ControlParams) -> pd.DataFrame:
    """Demonstration states and their increments ``stride`` frames later (EXP_3).

    ``poses`` is the ``poses.parquet`` table (peg pose in H per frame); the action of a
    frame is the increment to the pose ``stride`` frames later, clipped.
    """
    parts = []
    for k, (_, d) in enumerate(poses.groupby("demo", sort=True)):
        d = d.sort_values("frame")
        R = se3.quat_to_matrix(d[list(schemas.PEG_POSE[3:])].to_numpy())
        p = d[list(schemas.PEG_POSE[:3])].to_numpy()
        if len(p) <= stride:
            continue
        a = clip_action(pose_increment(R[:-stride], p[:-stride], R[stride:], p[stride:]),
                        control)
        parts.append(_rows(np.full(len(a), k), 0, 0, R[:-stride], p[:-stride], a)
                     .assign(step=np.arange(len(a))))
    return pd.concat(parts, ignore_index=True)
