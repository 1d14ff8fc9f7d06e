"""Stages align and models: outputs, model round trip, bad inputs."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from peginhole.config import params_from_dict
from peginhole.errors import InputError, ParamsError
from peginhole.skill.model import SkillModel
from peginhole.stages.align import run_align
from peginhole.stages.features import run_features
from peginhole.stages.models import run_models
from peginhole.stages.transforms import run_transforms

from conftest import leftovers, replace


@pytest.fixture
def features_dir(raw_dir, params, tmp_path):
    run_transforms(params, raw_dir, tmp_path / "poses")
    run_features(params, tmp_path / "poses" / "poses.parquet", tmp_path / "features")
    return tmp_path / "features"


def test_align_outputs(features_dir, params, tmp_path):
    run_align(params, "default", features_dir, tmp_path / "aligned")
    geo = pd.read_parquet(tmp_path / "aligned" / "geometric.parquet")
    cart = pd.read_parquet(tmp_path / "aligned" / "cartesian.parquet")
    assert list(geo.columns) == ["demo", "phase", "x", "z", "alpha", "beta"]
    assert list(cart.columns) == ["demo", "phase", "px", "py", "pz", "rx", "ry", "rz"]
    n = params.align.n_points
    assert (geo.groupby("demo").size() == n).all()
    assert (cart.groupby("demo").size() == n).all()
    meta = json.loads((tmp_path / "aligned" / "alignment.json").read_text())
    assert meta["geometric"]["distance_columns"] == ["x", "z", "beta"]  # α out by default
    assert meta["geometric"]["reference"] in meta["geometric"]["demos"]
    paths = pd.read_parquet(tmp_path / "aligned" / "paths.parquet")
    one = paths[(paths.representation == "geometric") & (paths.demo == "demo_000")]
    assert one.frame.iloc[0] == 0
    assert one.ref_frame.iloc[0] == 0
    assert np.all(np.diff(one.frame) >= 0)
    assert np.all(np.diff(one.ref_frame) >= 0)
    with_alpha = replace(params, "method", use_alpha=True)
    run_align(with_alpha, "default", features_dir, tmp_path / "aligned_alpha")
    meta = json.loads((tmp_path / "aligned_alpha" / "alignment.json").read_text())
    assert meta["geometric"]["distance_columns"] == ["x", "z", "alpha", "beta"]


def test_models_round_trip_exactly(features_dir, params, tmp_path):
    run_align(params, "default", features_dir, tmp_path / "aligned")
    fitted = run_models(params, "default", tmp_path / "aligned", tmp_path / "models")
    for name, model in fitted.items():
        loaded = SkillModel.load(tmp_path / "models" / name)
        for field in ("center", "scale", "phase", "mean_traj", "bounds", "likelihood_dims"):
            np.testing.assert_array_equal(getattr(loaded, field), getattr(model, field))
        np.testing.assert_array_equal(loaded.promp.cov_w, model.promp.cov_w)
        np.testing.assert_array_equal(loaded.promp.mean_w, model.promp.mean_w)
        np.testing.assert_array_equal(loaded.stages.cov, model.stages.cov)
        assert loaded.representation == name
        assert loaded.depth == model.depth
    meta = json.loads((tmp_path / "models" / "geometric.json").read_text())
    assert meta["format_version"] == 2
    assert meta["n_stages"] == len(meta["stage_phases"])


def test_single_demonstration(features_dir, params, tmp_path):
    path = features_dir / "geometric.parquet"
    df = pd.read_parquet(path)
    df[df.demo == "demo_000"].to_parquet(path, index=False)
    with pytest.raises(InputError, match=r"geometric\.parquet: column 'demo': expected at least "
                                         r"2 demonstrations .*, found 1"):
        run_align(params, "default", features_dir, tmp_path / "aligned")
    assert leftovers(tmp_path / "aligned") == []


def test_nan_in_features(features_dir, params, tmp_path):
    path = features_dir / "cartesian.parquet"
    df = pd.read_parquet(path)
    df.loc[12, "ry"] = np.nan
    df.to_parquet(path, index=False)
    with pytest.raises(InputError, match=r"cartesian\.parquet: column 'ry', row 12: expected a "
                                         r"finite number, found nan"):
        run_align(params, "default", features_dir, tmp_path / "aligned")
    assert leftovers(tmp_path / "aligned") == []


def test_sequences_shorter_than_the_basis_count(features_dir, params, tmp_path):
    short = replace(params, "align", n_points=10)
    run_align(short, "default", features_dir, tmp_path / "aligned")
    with pytest.raises(InputError, match=r"geometric\.parquet: column 'phase': expected at least "
                                         r"models\.n_basis=20 points per demonstration, found 10"):
        run_models(short, "default", tmp_path / "aligned", tmp_path / "models")
    assert leftovers(tmp_path / "models") == []


@pytest.mark.parametrize(("key", "value", "match"), [
    ("l_thre", 0.0, r"models\.l_thre: expected a positive distance"),
    ("t_thre", -0.1, r"models\.t_thre: expected a phase span in \(0, 1\]"),
    ("n_basis", 1, r"models\.n_basis: expected an integer in \[2, 200\]"),
])
def test_non_positive_thresholds_and_bad_model_params(key, value, match):
    with pytest.raises(ParamsError, match=match):
        params_from_dict({"models": {key: value}})


def test_missing_model_file(tmp_path):
    with pytest.raises(InputError, match=r"nothing\.json: file: expected a model file"):
        SkillModel.load(tmp_path / "nothing")
