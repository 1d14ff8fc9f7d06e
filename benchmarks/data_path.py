"""Benchmark the data path: stage wall times, rigid-fit accuracy, feature round trip.

Runs the real stage functions (demos -> transforms -> features) on ``params.yaml``
in a temporary folder and prints:

* each stage's wall time;
* the peg-pose error of ``transforms`` against the demonstrator's truth, per frame
  without smoothing and with the configured SE(3) smoothing (RMS, 95th percentile,
  max);
* the bias the noise leaves in the magnitudes x and beta at the end of the
  demonstrations (docs/method.md), raw and smoothed;
* the forward -> inverse round-trip error of the geometric map on 10,000 random poses.

Usage: ``python benchmarks/data_path.py [--params params.yaml]``
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation

from peginhole import schemas
from peginhole.config import load_params
from peginhole.maths.features import geometric_features, inverse_geometric_features
from peginhole.stages.demos import run_demos
from peginhole.stages.features import run_features
from peginhole.stages.transforms import run_transforms
from peginhole.task_space import tilt_of


def _errors(raw: Path, poses: Path) -> tuple[np.ndarray, np.ndarray]:
    truth = pd.read_parquet(raw / "truth.parquet")
    m = pd.read_parquet(poses).merge(truth, on=["demo", "frame"], suffixes=("", "_t"))
    pos, quat = list(schemas.PEG_POSE[:3]), list(schemas.PEG_POSE[3:])
    dp = np.linalg.norm(m[pos].to_numpy() - m[[c + "_t" for c in pos]].to_numpy(), axis=1)
    dr = (Rotation.from_quat(m[quat].to_numpy(copy=True))
          * Rotation.from_quat(m[[c + "_t" for c in quat]].to_numpy(copy=True)).inv()).magnitude()
    return dp, dr


def _stats(name: str, dp: np.ndarray, dr: np.ndarray) -> None:
    print(f"  {name:<22} position RMS {1e3 * np.sqrt(np.mean(dp**2)):.3f} mm, "
          f"p95 {1e3 * np.percentile(dp, 95):.3f} mm, max {1e3 * dp.max():.3f} mm | "
          f"rotation RMS {np.degrees(np.sqrt(np.mean(dr**2))):.3f} deg, "
          f"p95 {np.degrees(np.percentile(dr, 95)):.3f} deg, max {np.degrees(dr.max()):.3f} deg")


def _end_bias(features: Path, frames: int) -> str:
    geo = pd.read_parquet(features / "geometric.parquet")
    end = geo.groupby("demo").tail(frames).groupby("demo")[["x", "beta"]].mean()
    return (f"x {1e3 * end.x.min():.3f}-{1e3 * end.x.max():.3f} mm, "
            f"beta {np.degrees(end.beta.min()):.3f}-{np.degrees(end.beta.max()):.3f} deg")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--params", type=Path, default=Path("params.yaml"))
    args = parser.parse_args()
    params = load_params(args.params)
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        times = {}
        start = time.perf_counter()
        run_demos(params, tmp / "raw")
        times["demos"] = time.perf_counter() - start
        start = time.perf_counter()
        run_transforms(params, tmp / "raw", tmp / "poses")
        times["transforms"] = time.perf_counter() - start
        start = time.perf_counter()
        run_features(params, tmp / "poses" / "poses.parquet", tmp / "features")
        times["features"] = time.perf_counter() - start
        unsmoothed = dataclasses.replace(params, transforms=dataclasses.replace(
            params.transforms, smoothing_window_s=0.0))
        run_transforms(unsmoothed, tmp / "raw", tmp / "poses_raw")
        run_features(params, tmp / "poses_raw" / "poses.parquet", tmp / "features_raw")

        frames = len(pd.read_parquet(tmp / "poses" / "poses.parquet"))
        print(f"data path on {params.demos.n_demos} demonstrations, {frames} frames "
              f"(in-process, imports excluded):")
        for name, seconds in times.items():
            print(f"  stage {name:<11} {seconds:6.2f} s")
        print(f"rigid fit vs the demonstrator's truth (marker noise "
              f"{1e3 * params.demos.marker_noise_m:.2f} mm):")
        _stats("per frame, unsmoothed", *_errors(tmp / "raw", tmp / "poses_raw" / "poses.parquet"))
        _stats(f"smoothed {params.transforms.smoothing_window_s:.2f} s",
               *_errors(tmp / "raw", tmp / "poses" / "poses.parquet"))
        last = int(0.2 * params.demos.rate_hz)
        print(f"end-of-demonstration magnitudes (mean over the last {last} frames, per demo):")
        print(f"  unsmoothed: {_end_bias(tmp / 'features_raw', last)}")
        print(f"  smoothed:   {_end_bias(tmp / 'features', last)}")
        truth = pd.read_parquet(tmp / "raw" / "truth.parquet")
        R = Rotation.from_quat(truth[list(schemas.PEG_POSE[3:])].to_numpy(copy=True)).as_matrix()
        p = truth[list(schemas.PEG_POSE[:3])].to_numpy()
        true_end = truth.assign(x=np.hypot(p[:, 0], p[:, 1]), tilt=tilt_of(R))
        end = true_end.groupby("demo").tail(last).groupby("demo")[["x", "tilt"]].mean()
        print(f"  truth:      x {1e3 * end.x.min():.3f}-{1e3 * end.x.max():.3f} mm, "
              f"beta {np.degrees(end.tilt.min()):.3f}-{np.degrees(end.tilt.max()):.3f} deg")

    rng = np.random.default_rng(0)
    R = Rotation.random(10_000, random_state=1).as_matrix()
    p = rng.normal(scale=0.02, size=(10_000, 3))
    start = time.perf_counter()
    R2, p2 = inverse_geometric_features(geometric_features(R, p))
    elapsed = time.perf_counter() - start
    print(f"geometric map round trip on 10,000 random poses: max |dR| "
          f"{np.abs(R2 - R).max():.2e}, max |dp| {np.abs(p2 - p).max():.2e} m "
          f"({1e3 * elapsed:.1f} ms forward + inverse)")


if __name__ == "__main__":
    main()
