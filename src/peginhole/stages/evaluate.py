"""Stage ``evaluate``: PyBullet roll-outs of one experiment of the ``experiments`` table.

Every experiment runs on the same ``eval.n_episodes`` seeded initial states (and the
same per-episode seeds, so a cell's random errors are the same too), under each of
its control modes; a policy experiment runs every trained seed. Writes, per control
mode, ``<out>/<mode>/episodes.parquet`` and ``trajectories.parquet`` (with a ``seed``
column) and ``<metrics>/<mode>.json`` (:func:`peginhole.reporting.metrics.summarise`).
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import logging
from pathlib import Path
from typing import Any

import pandas as pd

from peginhole.artifacts import atomic_dir
from peginhole.config import Controller, Params
from peginhole.control.factory import experiment_controllers
from peginhole.reporting.metrics import summarise
from peginhole.sim.executors import open_eval_executor
from peginhole.sim.runner import evaluate, evaluation_states, write_results
from peginhole.sim.setup import env_kwargs

log = logging.getLogger(__name__)


def rollouts(params: Params, controllers: list[tuple[int, Any]], states, kwargs: dict[str, Any],
             trajectories: bool = True, pool: cf.Executor | None = None
             ) -> tuple[pd.DataFrame, pd.DataFrame | None]:
    """Episodes (and trajectories) of every ``(seed, controller)`` on ``states``.

    On ``pool`` if given (:func:`~peginhole.sim.executors.open_eval_executor`), else on
    an engine of their own.
    """
    episodes, traj = [], []
    for seed, controller in controllers:
        ep, tr = evaluate(controller, states, kwargs, workers=params.eval.workers or None,
                          trajectories=trajectories, seed=params.base.seed,
                          executor=params.eval.executor.value,
                          scheduler=params.eval.scheduler, pool=pool)
        episodes.append(ep.assign(seed=seed))
        if tr is not None:
            traj.append(tr.assign(seed=seed))
    return (pd.concat(episodes, ignore_index=True),
            pd.concat(traj, ignore_index=True) if traj else None)


def run_evaluate(params: Params, key: str, out: Path, metrics: Path, models: Path | None = None,
                 policies: Path | None = None) -> dict[str, dict[str, Any]]:
    """Evaluate experiment ``key``; write its results into ``out`` and metrics into ``metrics``."""
    e = params.experiments.get(key)
    controllers = experiment_controllers(params, e, models, policies)
    states = evaluation_states(params.base.seed, params.eval.n_episodes, params.task_space)
    summaries = {}
    with atomic_dir(out) as tmp_out, atomic_dir(metrics) as tmp_metrics, \
            open_eval_executor(params.eval) as pool:  # one engine for every mode and seed
        for mode in e.control_modes:
            episodes, traj = rollouts(params, controllers, states,
                                      env_kwargs(params, e.peg_diameter_m, mode), pool=pool)
            summary = summarise(key, e, mode.value, episodes, e.controller == Controller.POLICY)
            write_results(tmp_out / mode.value, episodes, traj)
            (tmp_metrics / f"{mode.value}.json").write_text(json.dumps(summary, indent=2) + "\n")
            summaries[mode.value] = summary
            log.info("evaluate: %s, %s: %.1f%% success [%.1f, %.1f] of %d (%d seeds)", key,
                     mode, 100 * summary["success_rate"], 100 * summary["wilson_low"],
                     100 * summary["wilson_high"], summary["n_episodes"], summary["n_seeds"])
    return summaries
