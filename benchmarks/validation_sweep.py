"""Any experiment of the table on the validation states, under a list of cell changes.

The tool behind every choice made by looking at roll-outs (gains, ζ, thresholds):
it draws ``--states`` states from the ``validation`` stream of ``base.seed`` (never
the evaluation states), builds the experiment's controllers exactly as the
``evaluate`` stage does (seed 0 of a policy experiment unless ``--all-seeds``), and
prints per cell change the success rate, the failure reasons, the median steps of
the successes and the p95 of their filtered peak force; with ``--all-seeds``, each
seed's rate on its share of the states too.

Usage::

    python benchmarks/validation_sweep.py exp_4 \\
        --changes '[{"sim.damping_ratio": 0.7}, {}, {"sim.damping_ratio": 2.0}]'
    python benchmarks/validation_sweep.py exp_6 --all-seeds \\
        --changes '[{"errors.hole_lateral_m": 0.001}, {"errors.hole_tilt_rad": 0.0349}]'
"""

from __future__ import annotations

import argparse
import ast
import time
from pathlib import Path

import numpy as np

from peginhole.config import load_params
from peginhole.evaluation.controllers import experiment_controllers, model_folder
from peginhole.evaluation.executors import open_executor
from peginhole.evaluation.seeds import run_seeds
from peginhole.evaluation.states import draw_states, episode_base_seed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("experiment", help="a key of the experiments table")
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--models", default="models", help="the models root")
    parser.add_argument("--policies", default="models/policies", help="the policies root")
    parser.add_argument("--states", type=int, default=200)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--mode", default=None, help="control mode (eval.headline_mode)")
    parser.add_argument("--all-seeds", action="store_true",
                        help="every trained seed, the states divided among them")
    parser.add_argument("--changes", default="[{}]", help="a list of cell changes")
    parser.add_argument("--episodes", type=Path, default=None,
                        help="write each change's episodes to <this>_<i>.csv (paired "
                             "comparisons: the same states and reset seeds for any run)")
    args = parser.parse_args()
    params = load_params(args.params)
    e = params.experiments.get(args.experiment)
    mode = args.mode or params.eval.headline_mode.value
    states = draw_states(params.base.seed, "validation", args.states, params.task_space)
    print(f"{args.experiment} on {args.states} validation states, {mode} control")
    with open_executor("process", args.workers) as pool:
        for i, change in enumerate(ast.literal_eval(args.changes)):
            cell = params.experiment_cell(e, mode)
            for key, value in change.items():
                cell = cell.with_factor(key, value)
            controllers = experiment_controllers(
                params, e, cell, model_folder(Path(args.models), e),
                Path(args.policies) / e.dataset if e.dataset else None)
            start = time.perf_counter()
            ep, _ = run_seeds(controllers if args.all_seeds else controllers[:1], states, cell,
                              pool, episode_base_seed(params.base.seed, "validation"),
                              share=args.all_seeds, progress=False)
            if args.episodes is not None:
                ep.to_csv(f"{args.episodes}_{i}.csv", index=False)
            ok = ep[ep["success"]]
            p95 = f"{np.percentile(ok['peak_filtered_force_n'], 95):.1f} N" if len(ok) else "-"
            steps = f"{ok['steps'].median():.0f}" if len(ok) else "-"
            per_seed = ""
            if args.all_seeds and ep["seed"].nunique() > 1:  # the states divided among them
                rates = ep.groupby("seed")["success"].mean()
                per_seed = " per seed " + " / ".join(f"{100 * r:.1f}" for r in rates) + " %"
            print(f"{change or 'nominal'}: {100 * ep['success'].mean():.1f}% of {len(ep)} "
                  f"{ep['failure_reason'].value_counts().to_dict()} steps {steps}, "
                  f"filtered peak p95 {p95}{per_seed} ({time.perf_counter() - start:.0f} s)",
                  flush=True)


if __name__ == "__main__":
    main()
