"""BC datasets and the MLP policy: contents, determinism, round trips, bad input."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import torch

from peginhole import schemas
from peginhole.bc.datasets import ACTION_COLUMNS, STATE_COLUMNS, naive_dataset
from peginhole.bc.policy import PolicyController, load_policy, save_policy, train_policy
from peginhole.config import Params, TrainParams
from peginhole.control.actions import pose_increment
from peginhole.errors import InputError
from peginhole.maths import se3
from peginhole.stages.align import run_align
from peginhole.stages.augment import control_stride, run_augment
from peginhole.stages.features import run_features
from peginhole.stages.models import run_models
from peginhole.stages.train import run_train
from peginhole.stages.transforms import run_transforms

from conftest import leftovers, replace

SMALL_TRAIN = TrainParams(max_epochs=4, patience=2, batch_size=64)


@pytest.fixture
def bc_dir(raw_dir, params, tmp_path):
    params = replace(params, "augment", n_starts=8, max_steps=60)
    run_transforms(params, raw_dir, tmp_path / "poses")
    run_features(tmp_path / "poses" / "poses.parquet", tmp_path / "features")
    run_align(params, tmp_path / "features", tmp_path / "aligned")
    run_models(params, tmp_path / "aligned", tmp_path / "models")
    run_augment(params, tmp_path / "models", tmp_path / "poses" / "poses.parquet",
                tmp_path / "features", tmp_path / "bc")
    return tmp_path


def test_datasets(bc_dir, params):
    for name in ("exp_1", "exp_2", "exp_3", "exp_1_literal"):
        df = pd.read_parquet(bc_dir / "bc" / f"{name}.parquet")
        assert list(df.columns) == ["start_id", "step", "copy", *STATE_COLUMNS, *ACTION_COLUMNS]
        a = df[list(ACTION_COLUMNS)].to_numpy()
        assert np.linalg.norm(a[:, :3], axis=1).max() <= params.control.max_step_m + 1e-12
        assert np.linalg.norm(a[:, 3:], axis=1).max() <= params.control.max_step_rad + 1e-12
        assert (df["s_qw"] >= 0).all()
    exp_1 = pd.read_parquet(bc_dir / "bc" / "exp_1.parquet")
    assert set(exp_1["copy"]) == {0, 1}
    assert exp_1["start_id"].nunique() == 8
    assert exp_1["s_pz"].min() < -0.005  # the roll-outs cover the insertion, not only starts


def test_naive_pairs_are_the_demonstrations_increments(bc_dir, params):
    poses = pd.read_parquet(bc_dir / "poses" / "poses.parquet")
    k = control_stride(params)
    assert k == round(params.demos.rate_hz * params.sim.substeps * params.sim.time_step_s)
    naive = naive_dataset(poses, k, params.control)
    d = poses[poses.demo == "demo_000"].sort_values("frame")
    R = se3.quat_to_matrix(d[list(schemas.PEG_POSE[3:])].to_numpy())
    p = d[list(schemas.PEG_POSE[:3])].to_numpy()
    first = naive[naive.start_id == 0]
    assert len(first) == len(d) - k
    np.testing.assert_allclose(first[list(ACTION_COLUMNS)].to_numpy()[5],
                               pose_increment(R[5:6], p[5:6], R[5 + k:6 + k], p[5 + k:6 + k])[0],
                               atol=1e-12)


def _toy(seed=0, n=1500):
    rng = np.random.default_rng(seed)
    s = rng.normal(size=(n, 7)) * 0.01
    a = np.tanh(s @ rng.normal(size=(7, 6)) * 50) * 1e-3
    return s, a


def test_training_is_deterministic_and_learns():
    s, a = _toy()
    p1, c1 = train_policy(s, a, SMALL_TRAIN, seed=3)
    p2, c2 = train_policy(s, a, SMALL_TRAIN, seed=3)
    for (k, v1), v2 in zip(p1.state_dict().items(), p2.state_dict().values(), strict=True):
        assert torch.equal(v1, v2), k
    assert c1 == c2
    learned = train_policy(s, a, replace(Params(), "train", max_epochs=30).train, seed=3)[1]
    shuffled = train_policy(s, a[np.random.default_rng(1).permutation(len(a))],
                            replace(Params(), "train", max_epochs=30).train, seed=3)[1]
    assert min(c["val_loss"] for c in learned) < 0.2
    assert min(c["val_loss"] for c in shuffled) > 0.8  # the negative case stays at chance


def test_save_load_and_torchscript_round_trip(tmp_path):
    s, a = _toy()
    policy, _ = train_policy(s, a, SMALL_TRAIN, seed=0)
    save_policy(policy, tmp_path / "p", SMALL_TRAIN)
    loaded = load_policy(tmp_path / "p")
    scripted = torch.jit.load(str(tmp_path / "p" / "policy.pt"))
    x = torch.tensor(s[:50])
    with torch.no_grad():
        ref = policy(x)
        assert torch.equal(loaded(x), ref)
        assert torch.equal(scripted(x), ref)
    controller = PolicyController(tmp_path / "p", Params().control)
    act = controller(s[0])
    assert act.shape == (6,)
    assert np.linalg.norm(act[:3]) <= Params().control.max_step_m + 1e-12


def test_train_stage_and_bad_datasets(bc_dir, params, tmp_path):
    quick = replace(params, "train", max_epochs=2, patience=1, batch_size=128)
    run_train(quick, bc_dir / "bc" / "exp_3.parquet", tmp_path / "policy")
    curve = pd.read_csv(tmp_path / "policy" / "curve.csv")
    assert list(curve.columns) == ["epoch", "train_loss", "val_loss"]
    assert {"weights.pt", "policy.pt", "policy.json"} <= set(leftovers(tmp_path / "policy"))
    bad = bc_dir / "bc" / "bad.parquet"
    pd.read_parquet(bc_dir / "bc" / "exp_3.parquet").drop(columns=["a_dry"]).to_parquet(bad)
    with pytest.raises(InputError, match=r"bad\.parquet: column 'a_dry': expected a column"):
        run_train(quick, bad, tmp_path / "bad_policy")
    pd.read_parquet(bc_dir / "bc" / "exp_3.parquet").head(5).to_parquet(bad)
    with pytest.raises(InputError, match=r"bad\.parquet: rows: expected at least 10"):
        run_train(quick, bad, tmp_path / "bad_policy")
    assert leftovers(tmp_path / "bad_policy") == []
