"""Stage features: output schema and values; bad poses files fail cleanly."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation

from peginhole import schemas
from peginhole.errors import InputError
from peginhole.maths.features import R_ALIGNED, GeometricFeatures, inverse_geometric_features
from peginhole.stages.features import run_features
from peginhole.stages.transforms import run_transforms

from conftest import leftovers, replace


@pytest.fixture
def poses_path(raw_dir, params, tmp_path):
    run_transforms(params, raw_dir, tmp_path / "poses")
    return tmp_path / "poses" / "poses.parquet"


def test_feature_tables(poses_path, params, tmp_path):
    run_features(params, poses_path, tmp_path / "features")
    geo = pd.read_parquet(tmp_path / "features" / "geometric.parquet")
    cart = pd.read_parquet(tmp_path / "features" / "cartesian.parquet")
    assert list(geo.columns) == list(schemas.GEOMETRIC)
    assert list(cart.columns) == list(schemas.CARTESIAN)
    poses = pd.read_parquet(poses_path)
    assert len(geo) == len(cart) == len(poses)
    # the geometric features describe exactly the stored relative pose
    R, p = inverse_geometric_features(GeometricFeatures.from_array(
        geo[list(schemas.GEOMETRIC[3:])].to_numpy()))
    R_rel = Rotation.from_quat(poses[list(schemas.REL_POSE[3:])].to_numpy(copy=True)).as_matrix()
    np.testing.assert_allclose(R, R_rel, atol=1e-9)
    np.testing.assert_allclose(p, poses[list(schemas.REL_POSE[:3])].to_numpy(), atol=1e-12)
    # Cartesian: the peg in the hole frame
    np.testing.assert_allclose(cart[["px", "py", "pz"]].to_numpy(),
                               poses[list(schemas.PEG_POSE[:3])].to_numpy())
    # relative encoding: the rotation vector of R0^T R, near zero tilt for an aligned peg
    R_c = Rotation.from_rotvec(cart[["rx", "ry", "rz"]].to_numpy(copy=True)).as_matrix()
    R_peg = Rotation.from_quat(poses[list(schemas.PEG_POSE[3:])].to_numpy(copy=True)).as_matrix()
    np.testing.assert_allclose(R_ALIGNED @ R_c, R_peg, atol=1e-9)
    ends_c = cart.groupby("demo").tail(10)
    assert np.degrees(np.hypot(ends_c.rx, ends_c.ry).max()) < 1.0  # tilt lives in (rx, ry)
    # every demonstration ends inserted: z near -depth, x and β small
    ends = geo.groupby("demo").tail(10)
    assert np.all(np.abs(ends.z + 0.012) < 1e-3)
    assert ends.x.max() < 1e-3
    assert np.degrees(ends.beta.max()) < 1.0


@pytest.mark.parametrize(("edit", "match"), [
    (lambda d: d.drop(columns=["rel_qw"]), r"column 'rel_qw': expected a column of that name"),
    (lambda d: d.rename(columns={"peg_px": "px"}), r"column 'peg_px': expected a column"),
    (lambda d: d.assign(peg_pz=np.where(d.index == 5, np.nan, d.peg_pz)),
     r"column 'peg_pz', row 5: expected a finite number, found nan"),
    (lambda d: d.assign(peg_px=d.peg_px * 1000, peg_py=d.peg_py * 1000, peg_pz=d.peg_pz * 1000),
     r"columns peg_px\.\.peg_pz: expected positions in metres"),
    (lambda d: d.assign(rel_qw=d.rel_qw + 0.5),
     r"columns rel_qx\.\.rel_qw, row 0: expected a unit quaternion"),
    (lambda d: d.assign(time=d.time[::-1].to_numpy()),
     r"column 'time', demo 'demo_000': expected timestamps increasing"),
    (lambda d: d.iloc[0:0], r"rows: expected at least one row"),
])
def test_bad_poses(poses_path, params, tmp_path, edit, match):
    edit(pd.read_parquet(poses_path)).to_parquet(poses_path, index=False)
    with pytest.raises(InputError, match=r"poses\.parquet: " + match):
        run_features(params, poses_path, tmp_path / "features")
    assert leftovers(tmp_path / "features") == []


def test_missing_poses_file(params, tmp_path):
    with pytest.raises(InputError, match=r"nothing\.parquet: file: expected an existing Parquet"):
        run_features(params, tmp_path / "nothing.parquet", tmp_path / "features")
    assert leftovers(tmp_path / "features") == []


def test_absolute_rotation_encoding_is_the_01_variant(poses_path, params, tmp_path):
    """``features.cartesian_rotation: absolute``: the rotation vector of R itself."""
    run_features(replace(params, "features", cartesian_rotation="absolute"), poses_path,
                 tmp_path / "features")
    cart = pd.read_parquet(tmp_path / "features" / "cartesian.parquet")
    poses = pd.read_parquet(poses_path)
    R_c = Rotation.from_rotvec(cart[["rx", "ry", "rz"]].to_numpy(copy=True)).as_matrix()
    R_peg = Rotation.from_quat(poses[list(schemas.PEG_POSE[3:])].to_numpy(copy=True)).as_matrix()
    np.testing.assert_allclose(R_c, R_peg, atol=1e-9)
    ends = cart.groupby("demo").tail(10)
    np.testing.assert_allclose(np.linalg.norm(ends[["rx", "ry", "rz"]], axis=1), np.pi,
                               atol=0.05)  # aligned pegs sit at the branch cut
