"""Stage ``robustness``: how success falls off with the errors of a real cell.

Each factor of ``robustness`` is varied alone from the nominal cell (params.yaml's
``parts``, ``sim`` and ``cell``), under the default control mode (``sim.controller``),
for every controller of ``robustness.controllers`` (keys of the experiments table; a
policy experiment of ``robustness.every_seed`` contributes every trained seed, the
point's states divided among them, state i to seed i mod seeds; the others run their
seed 0 on every state). Every point runs the same
``robustness.n_episodes`` seeded states with the same per-episode seeds for every
controller, so the curves are paired; a level equal to the nominal cell is evaluated
once and shared by the factors. Writes ``reports/robustness.json``
(``{controller: {factor: [{level, n, successes, success_rate, wilson_low, wilson_high,
per_seed, failure_reasons}]}}``), the episodes (``episodes.parquet``: controller,
factor, level, seed, state and outcome) and the figure (one panel a factor, one line a
controller, Wilson bands).
"""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from peginhole.artifacts import atomic_dir, atomic_file, write_table
from peginhole.config import Params
from peginhole.control.factory import experiment_controllers
from peginhole.reporting.metrics import failure_reasons
from peginhole.reporting.plots import plot_robustness
from peginhole.reporting.stats import wilson_interval
from peginhole.seeding import rng_for
from peginhole.sim.executors import open_eval_executor
from peginhole.sim.runner import evaluate
from peginhole.sim.setup import env_kwargs
from peginhole.task_space import peg_pose, policy_state, sample_task_space

log = logging.getLogger(__name__)

FACTORS = ("hole_lateral_error", "hole_tilt_error", "state_noise", "clearance", "friction",
           "peg_diameter", "damping_ratio")
"""The factors of ``robustness`` in params.yaml, in report order."""


def nominal_levels(params: Params) -> dict[str, float]:
    """The value of every factor in the nominal cell."""
    return {"hole_lateral_error": params.cell.hole_lateral_error_m,
            "hole_tilt_error": params.cell.hole_tilt_error_rad,
            "state_noise": params.cell.state_noise_pos_m,
            "clearance": params.parts.clearance_m, "friction": params.sim.friction,
            "peg_diameter": params.parts.peg_diameter_m,
            "damping_ratio": params.sim.damping_ratio}


def point_kwargs(params: Params, factor: str, level: float) -> dict[str, Any]:
    """Environment keyword arguments of the cell with ``factor`` at ``level``."""
    overrides: dict[str, Any] = {
        "hole_lateral_error": {"hole_lateral_error_m": level},
        "hole_tilt_error": {"hole_tilt_error_rad": level},
        "state_noise": {"state_noise_pos_m": level},
        "clearance": {"clearance": level},
        "friction": {"friction": level},
        "peg_diameter": {},
        "damping_ratio": {"damping_ratio": level},
    }[factor]
    diameter = level if factor == "peg_diameter" else params.parts.peg_diameter_m
    return env_kwargs(params, diameter, params.sim.controller, **overrides)


def robustness_states(params: Params) -> np.ndarray:
    """The seeded initial states ``(n, 7)`` of every robustness point."""
    R, p = peg_pose(sample_task_space(rng_for(params.base.seed, "robustness-states"),
                                      params.robustness.n_episodes, params.task_space))
    return policy_state(R, p)


def summarise_point(episodes: pd.DataFrame, level: float) -> dict[str, Any]:
    """One point of a curve: pooled over seeds, with the per-seed rates (each seed on its
    share of the states)."""
    n, k = len(episodes), int(episodes["success"].sum())
    low, high = wilson_interval(k, n)
    return {"level": level, "n": n, "successes": k, "success_rate": k / n if n else 0.0,
            "wilson_low": low, "wilson_high": high,
            "per_seed": [float(g["success"].mean()) for _, g in episodes.groupby("seed")],
            "failure_reasons": failure_reasons(episodes)}


def run_robustness(params: Params, models_root: Path, policies_root: Path, out: Path,
                   metrics: Path, figure: Path) -> dict[str, Any]:
    """Run the study; write the episodes into ``out``, ``metrics`` and ``figure``."""
    r = params.robustness
    states = robustness_states(params)
    nominal = nominal_levels(params)
    controllers = {}
    for key in r.controllers:
        e = params.experiments.get(key)
        seeded = experiment_controllers(
            params, e, models_root / e.reading if e.reading else None,
            policies_root / e.dataset if e.dataset else None)
        controllers[key] = seeded if key in r.every_seed else seeded[:1]  # (seed, controller)
    cache: dict[tuple[str, str, float], pd.DataFrame] = {}
    rows, result = [], {}
    with open_eval_executor(params.eval) as pool:  # one engine, and its workers, for every point
        for key, seeded in controllers.items():
            result[key] = {}
            for factor in FACTORS:
                points = []
                for level in getattr(r, factor):
                    at_nominal = np.isclose(level, nominal[factor], rtol=0, atol=1e-12)
                    cache_key = (key, "nominal", 0.0) if at_nominal else (key, factor, level)
                    if cache_key not in cache:
                        kwargs = point_kwargs(params, factor, level)
                        parts = []
                        for k, (seed, controller) in enumerate(seeded):
                            ids = np.arange(k, len(states), len(seeded))  # this seed's share
                            ep, _ = evaluate(controller, states[ids], kwargs,
                                             seed=params.base.seed, progress=False, pool=pool,
                                             state_ids=ids)
                            parts.append(ep.assign(seed=seed))
                        cache[cache_key] = pd.concat(parts, ignore_index=True)
                    episodes = cache[cache_key]
                    points.append(summarise_point(episodes, float(level)))
                    rows.append(episodes.assign(controller=key, factor=factor, level=float(level)))
                    log.info("robustness: %s, %s = %g: %.1f%% of %d", key, factor, level,
                             100 * points[-1]["success_rate"], points[-1]["n"])
                result[key][factor] = points
    with atomic_dir(out) as tmp, atomic_file(metrics) as tmp_metrics, \
            atomic_file(figure) as tmp_figure:  # all three replace their targets, or none
        write_table(pd.concat(rows, ignore_index=True), tmp / "episodes.parquet")
        tmp_metrics.write_text(json.dumps(result, indent=2) + "\n")
        plot_robustness(result, params.sim.controller.value, tmp_figure)
    return result
