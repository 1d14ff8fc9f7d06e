"""Export a behavioural-cloning dataset as a LeRobot dataset (format v3.0).

Written with pyarrow and pandas alone (LeRobot is not a dependency), in the layout
LeRobot's ``LeRobotDataset`` reads (codebase version ``v3.0``)::

    out/
      data/chunk-000/file-000.parquet           one row per frame
      meta/info.json                            schema, fps, counts, path templates
      meta/stats.json                           per-feature min/max/mean/std/count/quantiles
      meta/tasks.parquet                        the task text, index "task", column task_index
      meta/episodes/chunk-000/file-000.parquet  one row per episode

Episodes: one per ``(start_id, copy)``. ``copy == 0`` is a roll-out of the knowledge
action from one start state (EXP_1, EXP_2) or one demonstration (EXP_3), frames in
``step`` order; ``copy == k`` is the sequence of the k-th perturbed copies of those
states, each labelled with the knowledge action at the copy. Frames are ordered by
``start_id, copy, step``; ``frame_index`` counts the frames of an episode from 0 and
``timestamp = frame_index / fps``.

Features: ``observation.state`` (7: ``s_px, s_py, s_pz`` m, ``s_qx, s_qy, s_qz, s_qw``)
and ``action`` (6: ``a_dpx, a_dpy, a_dpz`` m, ``a_drx, a_dry, a_drz`` rad) as
fixed-size lists of float64, so the values are the source's bit for bit (cast to
float32 for training if the policy wants it); every other numeric column of the
source (``start_id``, ``step``, ``copy``, ...) as a scalar feature of its own dtype;
then LeRobot's ``timestamp`` (float32), ``frame_index``, ``episode_index``, ``index``,
``task_index`` (int64). Non-numeric columns are left out (logged).

All files go into one chunk and one file each, whatever their size (LeRobot's writer
starts a new file at 100 MB; its reader takes any size).
"""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from peginhole.artifacts import atomic_dir, read_table
from peginhole.bc.datasets import ACTION_COLUMNS, STATE_COLUMNS
from peginhole.errors import InputError

log = logging.getLogger(__name__)

CODEBASE_VERSION = "v3.0"
CHUNKS_SIZE = 1000
DATA_FILES_SIZE_IN_MB = 100
VIDEO_FILES_SIZE_IN_MB = 200
DATA_PATH = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
EPISODES_PATH = "meta/episodes/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
INFO_PATH = "meta/info.json"
STATS_PATH = "meta/stats.json"
TASKS_PATH = "meta/tasks.parquet"
QUANTILES = (0.01, 0.10, 0.50, 0.90, 0.99)
"""LeRobot's stats quantiles, stored as ``q01`` ... ``q99``."""

EPISODE_KEYS = ("start_id", "copy")
ORDER = ("start_id", "copy", "step")
STATE = "observation.state"
ACTION = "action"
DEFAULT_FEATURES = {
    "timestamp": "float32",
    "frame_index": "int64",
    "episode_index": "int64",
    "index": "int64",
    "task_index": "int64",
}
"""LeRobot's per-frame bookkeeping features, all of shape (1,)."""


def _feature_stats(values: np.ndarray) -> dict[str, Any]:
    """LeRobot stats of ``values (N, D)``: per-dimension lists, ``count [N]``."""
    v = values.astype(np.float64)
    stats = {"min": v.min(axis=0), "max": v.max(axis=0), "mean": v.mean(axis=0),
             "std": v.std(axis=0), "count": np.array([len(v)])}
    for q, val in zip(QUANTILES, np.quantile(v, QUANTILES, axis=0), strict=True):
        stats[f"q{round(q * 100):02d}"] = val
    return {k: a.tolist() for k, a in stats.items()}


def _frames(df: pd.DataFrame, extra: list[str], fps: float) -> dict[str, np.ndarray]:
    """Per-frame arrays of every feature, ``(N, D)`` for vectors and ``(N,)`` for scalars."""
    episode = df.groupby(list(EPISODE_KEYS), sort=False).ngroup().to_numpy(dtype=np.int64)
    frame_index = df.groupby(list(EPISODE_KEYS), sort=False).cumcount().to_numpy(np.int64)
    arrays: dict[str, np.ndarray] = {
        STATE: df[list(STATE_COLUMNS)].to_numpy(dtype=np.float64),
        ACTION: df[list(ACTION_COLUMNS)].to_numpy(dtype=np.float64),
    }
    for col in extra:
        arrays[col] = df[col].to_numpy()
    arrays["timestamp"] = (frame_index / fps).astype(np.float32)
    arrays["frame_index"] = frame_index
    arrays["episode_index"] = episode
    arrays["index"] = np.arange(len(df), dtype=np.int64)
    arrays["task_index"] = np.zeros(len(df), dtype=np.int64)
    return arrays


def _features(arrays: dict[str, np.ndarray]) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {
        STATE: {"dtype": "float64", "shape": [len(STATE_COLUMNS)], "names": list(STATE_COLUMNS)},
        ACTION: {"dtype": "float64", "shape": [len(ACTION_COLUMNS)],
                 "names": list(ACTION_COLUMNS)},
    }
    for key, a in arrays.items():
        if key not in out:
            out[key] = {"dtype": str(a.dtype), "shape": [1], "names": None}
    return out


def _column(a: np.ndarray) -> pa.Array:
    if a.ndim == 2:
        return pa.FixedSizeListArray.from_arrays(pa.array(a.ravel()), a.shape[1])
    return pa.array(a)


def _check_source(path: Path, df: pd.DataFrame) -> list[str]:
    """The extra numeric columns to carry; raise on reserved names and repeated frames."""
    known = {*ORDER, *STATE_COLUMNS, *ACTION_COLUMNS}
    reserved = {STATE, ACTION, *DEFAULT_FEATURES}
    extra, dropped = [], []
    for col in df.columns:
        if col in known:
            continue
        if col in reserved:
            raise InputError(path, f"column {col!r}", "no column named like a LeRobot feature",
                             f"{col!r}")
        if pd.api.types.is_numeric_dtype(df[col]) or pd.api.types.is_bool_dtype(df[col]):
            extra.append(col)
        else:
            dropped.append(col)
    if dropped:
        log.warning("export-lerobot: %s: non-numeric columns left out: %s", path, dropped)
    for col in ORDER:
        if not pd.api.types.is_integer_dtype(df[col]):
            raise InputError(path, f"column {col!r}", "integers", str(df[col].dtype))
    dup = df.duplicated(list(ORDER))
    if dup.any():
        row = int(np.flatnonzero(dup.to_numpy())[0])
        raise InputError(path, f"row {row}", "one row per (start_id, copy, step)",
                         f"a repeat of {tuple(int(v) for v in df.loc[df.index[row], list(ORDER)])}")
    return [*ORDER, *extra]


def export_lerobot(dataset: Path, out: Path, fps: float, task: str) -> None:
    """Write the BC dataset ``dataset`` (Parquet) as a LeRobot v3.0 dataset in folder ``out``.

    Parameters
    ----------
    dataset : a BC table (``start_id, step, copy``, ``s_px … s_qw``, ``a_dpx … a_drz``,
        optionally more numeric columns), e.g. ``data/bc/exp_1.parquet``.
    out : the dataset folder, replaced as a whole, atomically.
    fps : frames per second of the episodes (the control rate), Hz; written as an
        integer when it is one.
    task : the task description every frame carries (task_index 0).

    Raises
    ------
    InputError
        A missing file or column, a non-finite state or action, a repeated
        ``(start_id, copy, step)``, a column named like a LeRobot feature, fps not > 0
        or an empty task.
    """
    dataset, out = Path(dataset), Path(out)
    if not (np.isfinite(fps) and fps > 0):
        raise InputError(out, "fps", "a frame rate > 0 Hz", repr(fps))
    if not isinstance(task, str) or not task.strip():
        raise InputError(out, "task", "a task description", repr(task))
    df = read_table(dataset, [*ORDER, *STATE_COLUMNS, *ACTION_COLUMNS],
                    finite=[*STATE_COLUMNS, *ACTION_COLUMNS])
    carried = _check_source(dataset, df)
    df = df.sort_values(list(ORDER), kind="stable").reset_index(drop=True)
    arrays = _frames(df, carried, fps)
    features = _features(arrays)
    n_frames = len(df)
    episode = arrays["episode_index"]
    starts = np.flatnonzero(np.r_[True, episode[1:] != episode[:-1]])
    ends = np.r_[starts[1:], n_frames]
    stats = {k: _feature_stats(a.reshape(n_frames, -1)) for k, a in arrays.items()}
    episodes: dict[str, list[Any]] = {
        "episode_index": list(range(len(starts))),
        "tasks": [[task]] * len(starts),
        "length": (ends - starts).tolist(),
        "data/chunk_index": [0] * len(starts),
        "data/file_index": [0] * len(starts),
        "dataset_from_index": starts.tolist(),
        "dataset_to_index": ends.tolist(),
    }
    for key, a in arrays.items():
        per = [_feature_stats(a[s:e].reshape(e - s, -1)) for s, e in zip(starts, ends,
                                                                           strict=True)]
        for stat in per[0]:
            episodes[f"stats/{key}/{stat}"] = [p[stat] for p in per]
    episodes["meta/episodes/chunk_index"] = [0] * len(starts)
    episodes["meta/episodes/file_index"] = [0] * len(starts)
    info = {
        "codebase_version": CODEBASE_VERSION,
        "robot_type": None,
        "total_episodes": len(starts),
        "total_frames": n_frames,
        "total_tasks": 1,
        "chunks_size": CHUNKS_SIZE,
        "data_files_size_in_mb": DATA_FILES_SIZE_IN_MB,
        "video_files_size_in_mb": VIDEO_FILES_SIZE_IN_MB,
        "fps": int(fps) if float(fps).is_integer() else float(fps),
        "splits": {"train": f"0:{len(starts)}"},
        "data_path": DATA_PATH,
        "video_path": None,
        "features": features,
    }
    with atomic_dir(out) as tmp:
        data_file = tmp / DATA_PATH.format(chunk_index=0, file_index=0)
        episodes_file = tmp / EPISODES_PATH.format(chunk_index=0, file_index=0)
        for f in (data_file, episodes_file):
            f.parent.mkdir(parents=True)
        table = pa.table({k: _column(a) for k, a in arrays.items()})
        pq.write_table(table, data_file, compression="snappy")
        pq.write_table(pa.Table.from_pydict(episodes), episodes_file, compression="snappy")
        pd.DataFrame({"task_index": [0]}, index=pd.Index([task], name="task")).to_parquet(
            tmp / TASKS_PATH)
        (tmp / INFO_PATH).write_text(json.dumps(info, indent=4) + "\n")
        (tmp / STATS_PATH).write_text(json.dumps(stats, indent=4) + "\n")
    log.info("export-lerobot: %d episodes, %d frames to %s", len(starts), n_frames, out)
