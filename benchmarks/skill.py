"""Benchmark the skill model: batched knowledge actions, DTW alignment, oracle agreement.

Prints:
* the wall time of 100,000 knowledge actions in one batched call, and of a per-state
  loop over the same function (timed on ``--loop-states`` states and scaled), with
  their ratio;
* the wall time of the DTW alignment of 20 demonstrations of 1,500 frames each
  (medoid by pairwise DTW, warping paths, resampling);
* the largest differences to the oracles: dtaidistance (DTW distances and paths) and
  movement_primitives (ridge weights, via-point conditioning), when installed.

Usage: ``python benchmarks/skill.py [--params params.yaml] [--loop-states 2000]``
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from peginhole.config import load_params
from peginhole.maths import dtw
from peginhole.maths.promp import ProMP, basis, ridge_weights
from peginhole.seeding import rng_for
from peginhole.skill.alignment import align_demonstrations
from peginhole.skill.build import build_model
from peginhole.skill.knowledge import knowledge_action
from peginhole.stages.demos import run_demos
from peginhole.stages.features import run_features
from peginhole.stages.transforms import run_transforms
from peginhole.task_space import peg_pose, sample_task_space


def bench_knowledge(params, loop_states: int) -> None:
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        run_demos(params, tmp / "raw")
        run_transforms(params, tmp / "raw", tmp / "poses")
        run_features(params, tmp / "poses" / "poses.parquet", tmp / "features")
        for rep in ("geometric", "cartesian"):
            table = pd.read_parquet(tmp / "features" / f"{rep}.parquet")
            _, model = build_model(table, rep, params.align, params.models, params.method,
                                   params.parts.depth_m)
            R, p = peg_pose(sample_task_space(rng_for(0, "bench"), 100_000, params.task_space))
            start = time.perf_counter()
            knowledge_action(model, R, p, params.method, params.control)
            batched = time.perf_counter() - start
            start = time.perf_counter()
            for i in range(loop_states):
                knowledge_action(model, R[i:i + 1], p[i:i + 1], params.method, params.control)
            per_state = (time.perf_counter() - start) / loop_states
            print(f"knowledge action, {rep:<9}: 100,000 batched {batched:6.2f} s | per-state loop "
                  f"{1e3 * per_state:.3f} ms/state -> {per_state * 1e5:7.1f} s for 100,000 "
                  f"(timed on {loop_states}) | ratio {per_state * 1e5 / batched:6.1f}x")


def bench_dtw() -> None:
    rng = np.random.default_rng(0)
    t = np.linspace(0.0, 1.0, 1500)
    seqs = []
    for _ in range(20):
        warp = np.sort(rng.uniform(0, 1, 1500))
        warp = (warp - warp[0]) / (warp[-1] - warp[0])
        base = np.column_stack([np.exp(-5 * t), np.cos(3 * t), np.sin(2 * t), t**2])
        seqs.append(np.column_stack([np.interp(warp, t, base[:, k]) for k in range(4)])
                    + rng.normal(scale=0.01, size=(1500, 4)))
    start = time.perf_counter()
    align_demonstrations([f"d{i}" for i in range(20)], seqs, np.ones(4, bool), 200)
    print(f"DTW alignment of 20 demonstrations x 1,500 frames x 4 features: "
          f"{time.perf_counter() - start:.2f} s (190 pairwise distances, 19 paths)")


def oracle_agreement() -> None:
    try:
        from dtaidistance import dtw_ndim
        from movement_primitives.promp import ProMP as OracleProMP
    except ImportError:
        print("oracles not installed (pip install -e '.[dev]'): agreement not measured")
        return
    rng = np.random.default_rng(1)
    d_err, path_equal = 0.0, 0
    for _ in range(50):
        a = rng.normal(size=(rng.integers(20, 200), 4))
        b = rng.normal(size=(rng.integers(20, 200), 4))
        ours = dtw.dtw_path(a, b, "sqeuclidean")
        d_err = max(d_err, abs(ours.distance - dtw_ndim.distance(a, b, use_c=True)),
                    abs(dtw.dtw_distance(a, b) - dtw_ndim.distance(
                        a, b, use_c=True, inner_dist="euclidean")))
        path_equal += np.array_equal(ours.path, np.array(dtw_ndim.warping_path(a, b, use_c=True)))
    print(f"dtaidistance: max |distance difference| {d_err:.2e} over 50 random pairs "
          f"(both metrics); identical warping paths {path_equal}/50")
    t = np.linspace(0, 1, 150)
    Y = np.stack([np.column_stack([np.sin(2 * np.pi * (t + s)) * a for a, s in
                                   rng.normal(size=(4, 2))]) for _ in range(8)])
    w_err, c_err = 0.0, 0.0
    ours_w = ridge_weights(basis(t, 12, 0.7), Y, 1e-8)
    oracle = OracleProMP(n_dims=4, n_weights_per_dim=12)
    for i in range(8):
        w_err = max(w_err, np.abs(ours_w[i].ravel() - oracle.weights(t.copy(), Y[i],
                                                                      lmbda=1e-8)).max())
    model = ProMP.fit(t, Y, 12, ridge=1e-8, regulariser=1e-6, joint=True)
    oracle.from_weight_distribution(model.mean_w.ravel().copy(), model.cov_w.copy())
    phases, values = rng.uniform(0, 1, 20), rng.normal(size=(20, 4))
    mean_w, cov_w = model.condition(phases, values, 1e-3)
    for b in range(20):
        c = oracle.condition_position(values[b], 1e-3 * np.eye(4), t=phases[b])
        c_err = max(c_err, np.abs(mean_w[b].ravel() - c.weight_mean).max(),
                    np.abs(cov_w[b] - c.weight_cov).max())
    print(f"movement_primitives: max |ridge weight difference| {w_err:.2e}; max |conditioned "
          f"weight mean/cov difference| {c_err:.2e} (20 via points, joint ProMP)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--params", type=Path, default=Path("params.yaml"))
    parser.add_argument("--loop-states", type=int, default=2000)
    args = parser.parse_args()
    bench_knowledge(load_params(args.params), args.loop_states)
    bench_dtw()
    oracle_agreement()


if __name__ == "__main__":
    main()
