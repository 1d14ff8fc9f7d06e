"""LeRobot v3.0 export of a BC dataset: layout, metadata, and an exact read-back."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from peginhole.bc.datasets import ACTION_COLUMNS, STATE_COLUMNS
from peginhole.errors import InputError
from peginhole.export.lerobot import export_lerobot

from conftest import leftovers

TASK = "insert the peg into the hole"
STARTS, COPIES = 3, 2


def bc_table(rng: np.random.Generator) -> pd.DataFrame:
    """A small BC table like ``knowledge_dataset``'s: roll-outs of 5, 6, 7 steps, 2 copies,
    rows in its step-major order, plus an extra numeric and a text column."""
    parts = []
    for step in range(7):
        for start in range(STARTS):
            if step >= 5 + start:
                continue
            for copy in range(COPIES):
                q = rng.normal(size=4)
                q = q / np.linalg.norm(q) * np.sign(q[3])
                parts.append({"start_id": start, "step": step, "copy": copy,
                              **dict(zip(STATE_COLUMNS, [*rng.normal(0, 0.01, 3), *q],
                                         strict=True)),
                              **dict(zip(ACTION_COLUMNS, rng.normal(0, 1e-3, 6), strict=True)),
                              "clipped": bool(rng.random() < 0.5), "note": "x"})
    return pd.DataFrame(parts)


@pytest.fixture
def exported(tmp_path: Path) -> tuple[pd.DataFrame, Path]:
    source = bc_table(np.random.default_rng(7))
    source.to_parquet(tmp_path / "exp_1.parquet", index=False)
    export_lerobot(tmp_path / "exp_1.parquet", tmp_path / "lerobot", 58.8, TASK)
    return source, tmp_path / "lerobot"


def test_layout_and_info(exported):
    source, out = exported
    files = sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file())
    assert files == ["data/chunk-000/file-000.parquet", "meta/episodes/chunk-000/file-000.parquet",
                     "meta/info.json", "meta/stats.json", "meta/tasks.parquet"]
    info = json.loads((out / "meta" / "info.json").read_text())
    n_frames = len(source)
    assert info["codebase_version"] == "v3.0"
    assert info["fps"] == 58.8
    assert (info["total_episodes"], info["total_frames"], info["total_tasks"]) == (
        STARTS * COPIES, n_frames, 1)
    assert info["splits"] == {"train": f"0:{STARTS * COPIES}"}
    assert info["data_path"] == "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
    assert info["video_path"] is None
    f = info["features"]
    assert f["observation.state"] == {"dtype": "float64", "shape": [7],
                                      "names": list(STATE_COLUMNS)}
    assert f["action"] == {"dtype": "float64", "shape": [6], "names": list(ACTION_COLUMNS)}
    assert f["timestamp"] == {"dtype": "float32", "shape": [1], "names": None}
    for key in ("frame_index", "episode_index", "index", "task_index", "start_id", "step", "copy"):
        assert f[key] == {"dtype": "int64", "shape": [1], "names": None}
    assert f["clipped"]["dtype"] == "bool"
    assert "note" not in f  # not numeric
    schema = pq.read_schema(out / "data" / "chunk-000" / "file-000.parquet")
    assert schema.names == list(f)
    assert schema.field("observation.state").type == pa.list_(pa.float64(), 7)
    assert schema.field("action").type == pa.list_(pa.float64(), 6)
    tasks = pd.read_parquet(out / "meta" / "tasks.parquet")
    assert list(tasks.index) == [TASK]
    assert tasks.index.name == "task"
    assert tasks["task_index"].tolist() == [0]


def test_data_read_back_equals_the_source(exported):
    source, out = exported
    data = pq.read_table(out / "data" / "chunk-000" / "file-000.parquet")
    state = np.array(data.column("observation.state").to_pylist())
    action = np.array(data.column("action").to_pylist())
    back = pd.DataFrame(np.hstack([state, action]), columns=[*STATE_COLUMNS, *ACTION_COLUMNS])
    for col in ("start_id", "step", "copy", "clipped"):
        back.insert(len(back.columns), col, data.column(col).to_numpy())
    expected = source.drop(columns="note").sort_values(["start_id", "copy", "step"])
    pd.testing.assert_frame_equal(back[expected.columns], expected.reset_index(drop=True),
                                  check_exact=True)
    d = data.select(["episode_index", "frame_index", "index", "task_index", "timestamp"]
                    ).to_pandas()
    assert d["index"].tolist() == list(range(len(source)))
    assert (d["task_index"] == 0).all()
    # one episode per (start_id, copy), frames in step order
    keys = list(zip(back["start_id"], back["copy"], strict=True))
    assert d["episode_index"].tolist() == [sorted(set(keys)).index(k) for k in keys]
    np.testing.assert_array_equal(d["frame_index"], back["step"])
    np.testing.assert_array_equal(d["timestamp"], (back["step"] / 58.8).astype(np.float32))


def test_episodes_and_stats(exported):
    source, out = exported
    ep = pd.read_parquet(out / "meta" / "episodes" / "chunk-000" / "file-000.parquet")
    lengths = [5, 5, 6, 6, 7, 7]  # start 0, 1, 2 x copies 0, 1
    assert ep["episode_index"].tolist() == list(range(6))
    assert ep["length"].tolist() == lengths
    assert ep["dataset_from_index"].tolist() == np.cumsum([0, *lengths[:-1]]).tolist()
    assert ep["dataset_to_index"].tolist() == np.cumsum(lengths).tolist()
    assert [list(t) for t in ep["tasks"]] == [[TASK]] * 6
    for col in ("data/chunk_index", "data/file_index", "meta/episodes/chunk_index",
                "meta/episodes/file_index"):
        assert (ep[col] == 0).all()
    first = source[(source["start_id"] == 0) & (source["copy"] == 0)]
    np.testing.assert_allclose(ep["stats/action/mean"][0], first[list(ACTION_COLUMNS)].mean(),
                               rtol=1e-12)
    assert ep["stats/observation.state/count"][0].tolist() == [5]
    stats = json.loads((out / "meta" / "stats.json").read_text())
    s = stats["observation.state"]
    assert set(s) == {"min", "max", "mean", "std", "count", "q01", "q10", "q50", "q90", "q99"}
    np.testing.assert_allclose(s["mean"], source[list(STATE_COLUMNS)].mean(), rtol=1e-12)
    np.testing.assert_allclose(s["std"], source[list(STATE_COLUMNS)].std(ddof=0), rtol=1e-12)
    np.testing.assert_allclose(s["q50"], source[list(STATE_COLUMNS)].median(), rtol=1e-12)
    assert s["count"] == [len(source)]
    assert stats["index"]["max"] == [len(source) - 1]


def test_bad_inputs_leave_nothing(tmp_path):
    df = bc_table(np.random.default_rng(1))
    dup = pd.concat([df, df.iloc[[3]]], ignore_index=True)
    dup.to_parquet(tmp_path / "dup.parquet", index=False)
    with pytest.raises(InputError, match=r"dup\.parquet: row \d+: expected one row per "
                       r"\(start_id, copy, step\), found a repeat of \(1, 1, 0\)"):
        export_lerobot(tmp_path / "dup.parquet", tmp_path / "out", 60, TASK)
    assert leftovers(tmp_path / "out") == []
    df.drop(columns="a_drz").to_parquet(tmp_path / "short.parquet", index=False)
    with pytest.raises(InputError, match=r"short\.parquet: column 'a_drz': expected a column"):
        export_lerobot(tmp_path / "short.parquet", tmp_path / "out", 60, TASK)
    with pytest.raises(InputError, match=r"fps: expected a frame rate > 0 Hz, found 0"):
        export_lerobot(tmp_path / "dup.parquet", tmp_path / "out", 0, TASK)
    assert leftovers(tmp_path / "out") == []
