"""Stage transforms: recovers the demonstrator's poses; gaps; every bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation

from peginhole import schemas
from peginhole.demos.raw_io import read_raw_demo, write_raw_demo
from peginhole.demos.rigid_bodies import read_rigid_bodies
from peginhole.errors import InputError
from peginhole.stages.demos import run_demos
from peginhole.stages.transforms import run_transforms, segments_from_raw

from conftest import leftovers, replace, small_params


def pose_errors(raw_dir: Path, poses: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """Tip position error (m) and rotation error (rad) against the demonstrator's truth."""
    truth = pd.read_parquet(raw_dir / "truth.parquet")
    m = poses.merge(truth, on=["demo", "frame"], suffixes=("", "_true"))
    assert len(m) == len(poses)
    pos = list(schemas.PEG_POSE[:3])
    quat = list(schemas.PEG_POSE[3:])
    dp = np.linalg.norm(m[pos].to_numpy() - m[[c + "_true" for c in pos]].to_numpy(), axis=1)
    dr = (Rotation.from_quat(m[quat].to_numpy())
          * Rotation.from_quat(m[[c + "_true" for c in quat]].to_numpy()).inv()).magnitude()
    return dp, dr


def test_recovers_the_demonstrators_poses_at_default_noise(tmp_path):
    params = small_params(demos={"n_demos": 4, "duration_min_s": 4.0, "duration_max_s": 6.0})
    run_demos(params, tmp_path / "raw")
    run_transforms(params, tmp_path / "raw", tmp_path / "poses")
    poses = pd.read_parquet(tmp_path / "poses" / "poses.parquet")
    dp, dr = pose_errors(tmp_path / "raw", poses)
    print(f"smoothed: position RMS {1e3 * np.sqrt(np.mean(dp**2)):.3f} mm, "
          f"rotation RMS {np.degrees(np.sqrt(np.mean(dr**2))):.3f} deg")
    assert np.sqrt(np.mean(dp**2)) < 0.5e-3
    assert np.degrees(np.sqrt(np.mean(dr**2))) < 0.5
    assert np.percentile(dp, 99) < 1e-3
    # the per-frame fit without smoothing is noisier: the smoothing does real work
    raw_params = replace(params, "transforms", smoothing_window_s=0.0)
    run_transforms(raw_params, tmp_path / "raw", tmp_path / "unsmoothed")
    dp0, dr0 = pose_errors(tmp_path / "raw",
                           pd.read_parquet(tmp_path / "unsmoothed" / "poses.parquet"))
    assert np.sqrt(np.mean(dp0**2)) > 1.5 * np.sqrt(np.mean(dp**2))
    assert np.sqrt(np.mean(dr0**2)) > 1.5 * np.sqrt(np.mean(dr**2))


def test_output_schema_and_conventions(raw_dir, params, tmp_path):
    run_transforms(params, raw_dir, tmp_path / "poses")
    poses = pd.read_parquet(tmp_path / "poses" / "poses.parquet")
    assert list(poses.columns) == list(schemas.POSES)
    assert (poses["peg_qw"] >= 0).all()
    assert (poses["rel_qw"] >= 0).all()
    # rel is the inverse of peg (Eq. 1: the hole in the peg frame)
    R_peg = Rotation.from_quat(poses[list(schemas.PEG_POSE[3:])].to_numpy())
    R_rel = Rotation.from_quat(poses[list(schemas.REL_POSE[3:])].to_numpy())
    assert (R_peg * R_rel).magnitude().max() < 1e-9
    p_rel = poses[list(schemas.REL_POSE[:3])].to_numpy()
    p_peg = poses[list(schemas.PEG_POSE[:3])].to_numpy()
    np.testing.assert_allclose(R_peg.apply(p_rel.copy()), -p_peg,
                               atol=1e-12)
    report = json.loads((tmp_path / "poses" / "report.json").read_text())
    assert set(report) == {"demo_000", "demo_001", "demo_002"}
    assert all(e["status"] == "kept" for e in report.values())


def _blank(raw_dir: Path, demo: str, body: str, markers: list[str], frames: slice) -> None:
    path = raw_dir / f"{demo}.csv"
    df = pd.read_csv(path)
    for m in markers:
        df.loc[df.index[frames], [f"{body}_{m}_{a}" for a in "xyz"]] = np.nan
    df.to_csv(path, index=False)


def test_short_gaps_are_interpolated_long_ones_drop_or_split(raw_dir, params, tmp_path):
    _blank(raw_dir, "demo_000", "peg", ["m1", "m2"], slice(100, 108))  # 8 frames: < 3 markers
    _blank(raw_dir, "demo_001", "hole", ["m1", "m2", "m3"], slice(150, 190))  # 40 frames
    run_transforms(params, raw_dir, tmp_path / "drop")
    poses = pd.read_parquet(tmp_path / "drop" / "poses.parquet")
    report = json.loads((tmp_path / "drop" / "report.json").read_text())
    d0 = poses[poses.demo == "demo_000"].set_index("frame")
    assert d0.loc[100:107, "interpolated"].all()
    assert d0.loc[100:107, "residual_peg_m"].isna().all()
    assert report["demo_000"]["status"] == "kept"
    assert report["demo_001"]["status"] == "dropped"
    assert "longer than max_gap_frames=12" in report["demo_001"]["reason"]
    assert "demo_001" not in set(poses.demo)

    split = replace(params, "transforms", long_gap="split", min_segment_frames=100)
    run_transforms(split, raw_dir, tmp_path / "split")
    poses = pd.read_parquet(tmp_path / "split" / "poses.parquet")
    pieces = sorted(d for d in poses.demo.unique() if d.startswith("demo_001"))
    assert pieces == ["demo_001.0", "demo_001.1"]
    assert poses[poses.demo == "demo_001.0"].frame.max() == 149
    assert poses[poses.demo == "demo_001.1"].frame.min() == 190


def test_interpolated_gap_is_close_to_the_truth(raw_dir, params):
    bodies = read_rigid_bodies(raw_dir / "rigid_bodies.json")
    raw = read_raw_demo(raw_dir / "demo_002.csv", bodies)
    raw.markers["peg"][200:210] = np.nan
    (seg,), entry = segments_from_raw(raw, bodies, params.transforms)
    assert entry["interpolated_frames"] == 10
    truth = pd.read_parquet(raw_dir / "truth.parquet").query("demo == 'demo_002'")
    true_p = truth[list(schemas.PEG_POSE[:3])].to_numpy()[seg.frame]
    assert np.abs(seg.p[200:210] - true_p[200:210]).max() < 1e-3


# ---- bad inputs: one clear message naming file and field, no artefact left behind ----

def _expect_failure(params, raw_dir: Path, out: Path, match: str) -> None:
    with pytest.raises(InputError, match=match):
        run_transforms(params, raw_dir, out)
    assert leftovers(out) == []


def test_missing_and_renamed_columns(raw_dir, params, tmp_path):
    df = pd.read_csv(raw_dir / "demo_001.csv")
    df.drop(columns=["peg_m3_y"]).to_csv(raw_dir / "demo_001.csv", index=False)
    _expect_failure(params, raw_dir, tmp_path / "out",
                    r"demo_001\.csv: column 'peg_m3_y': expected a column of that name")
    df.rename(columns={"time": "Time"}).to_csv(raw_dir / "demo_001.csv", index=False)
    _expect_failure(params, raw_dir, tmp_path / "out",
                    r"demo_001\.csv: column 'time': expected a column of that name, "
                    r"found column 'Time'")


def test_non_monotonic_and_missing_timestamps(raw_dir, params, tmp_path):
    df = pd.read_csv(raw_dir / "demo_002.csv")
    bad = df.copy()
    bad.loc[50, "time"] = bad.loc[48, "time"]
    bad.to_csv(raw_dir / "demo_002.csv", index=False)
    _expect_failure(params, raw_dir, tmp_path / "out",
                    r"demo_002\.csv: column 'time', row 50: expected timestamps increasing")
    bad = df.copy()
    bad.loc[7, "time"] = np.nan
    bad.to_csv(raw_dir / "demo_002.csv", index=False)
    _expect_failure(params, raw_dir, tmp_path / "out",
                    r"demo_002\.csv: column 'time', row 7: expected a finite timestamp")
    bad = df.copy().astype({"peg_m1_x": object})
    bad.loc[9, "peg_m1_x"] = "n/a?"
    bad.to_csv(raw_dir / "demo_002.csv", index=False)
    _expect_failure(params, raw_dir, tmp_path / "out",
                    r"column 'peg_m1_x', row 9: expected a number, found 'n/a\?'")


def test_millimetres_instead_of_metres(raw_dir, params, tmp_path):
    df = pd.read_csv(raw_dir / "demo_000.csv")
    cols = [c for c in df.columns if c.startswith("peg_")]
    df[cols] *= 1000.0
    df.to_csv(raw_dir / "demo_000.csv", index=False)
    _expect_failure(params, raw_dir, tmp_path / "out",
                    r"demo_000\.csv: columns peg_\*: expected marker coordinates in metres, "
                    r"found spacing 10[0-9][0-9] times the rigid-body definition \(millimetres\?\)")


def test_layout_that_does_not_match_the_definition(raw_dir, params, tmp_path):
    doc = json.loads((raw_dir / "rigid_bodies.json").read_text())
    doc["bodies"]["hole"]["markers"] = {k: [2 * c for c in v]
                                        for k, v in doc["bodies"]["hole"]["markers"].items()}
    (raw_dir / "rigid_bodies.json").write_text(json.dumps(doc))
    _expect_failure(params, raw_dir, tmp_path / "out",
                    r"columns hole_\*: expected marker spacing matching the rigid-body definition")


@pytest.mark.parametrize(("edit", "match"), [
    (lambda d: d["bodies"]["peg"]["markers"].pop("m4") and d["bodies"]["peg"]["markers"].pop(
        "m3"), r"bodies\.peg\.markers: expected at least 3 markers, found 2"),
    (lambda d: d["bodies"]["hole"].update(markers={"a": [0, 0, 0], "b": [0.05, 0, 0],
                                                   "c": [0.1, 0, 0]}),
     r"bodies\.hole\.markers: expected a non-collinear marker layout"),
    (lambda d: d.update(units="mm"), r"units: expected 'm' \(marker coordinates in metres\)"),
    (lambda d: d["bodies"].pop("hole"), r"bodies\.hole\.markers: expected a mapping"),
])
def test_bad_rigid_body_definitions(raw_dir, params, tmp_path, edit, match):
    doc = json.loads((raw_dir / "rigid_bodies.json").read_text())
    edit(doc)
    (raw_dir / "rigid_bodies.json").write_text(json.dumps(doc))
    _expect_failure(params, raw_dir, tmp_path / "out", r"rigid_bodies\.json: " + match)


def test_too_few_usable_demonstrations(raw_dir, params, tmp_path):
    for demo in ("demo_000", "demo_001"):
        _blank(raw_dir, demo, "peg", ["m1", "m2"], slice(100, 160))
    _expect_failure(params, raw_dir, tmp_path / "out",
                    r"raw: demonstrations: expected at least 2 usable demonstrations, found 1 "
                    r"\(demo_000: 1 gap\(s\) longer than max_gap_frames=12")


def test_empty_raw_folder(params, tmp_path):
    (tmp_path / "raw").mkdir()
    _expect_failure(params, tmp_path / "raw", tmp_path / "out",
                    r"rigid_bodies\.json: file: expected a rigid-body definition file, "
                    r"found no such file")


def test_round_trip_of_the_raw_schema(raw_dir, tmp_path):
    bodies = read_rigid_bodies(raw_dir / "rigid_bodies.json")
    raw = read_raw_demo(raw_dir / "demo_000.csv", bodies)
    write_raw_demo(tmp_path / "demo_000.csv", raw.time, raw.markers, bodies)
    again = read_raw_demo(tmp_path / "demo_000.csv", bodies)
    np.testing.assert_array_equal(again.time, raw.time)
    for name in bodies:
        np.testing.assert_array_equal(np.isnan(again.markers[name]), np.isnan(raw.markers[name]))
        np.testing.assert_allclose(again.markers[name], raw.markers[name], atol=5e-7)
