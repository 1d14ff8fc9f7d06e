"""Stage ``evaluate``: PyBullet roll-outs of one experiment (expanded in dvc.yaml).

Controllers: ``policy`` (a trained BC policy, EXP_1..EXP_3, Gen_1, Gen_2) or
``knowledge`` (the ProMP-only controllers EXP_4, EXP_5: the knowledge action at every
step, with stage history). Every experiment runs on the same ``eval.n_episodes``
seeded initial states. Writes ``episodes.parquet`` and ``trajectories.parquet`` and a
metrics JSON: success rate with its 95 % Wilson interval, mean steps to success,
failure reasons counted.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any

import pandas as pd

from peginhole.artifacts import atomic_file
from peginhole.bc.policy import PolicyController
from peginhole.config import Params
from peginhole.control.knowledge_controller import KnowledgeController
from peginhole.errors import ParamsError
from peginhole.reporting.stats import wilson_interval
from peginhole.sim.runner import evaluate, evaluation_states, write_results
from peginhole.skill.build import build_model
from peginhole.skill.model import SkillModel
from peginhole.stages.align import read_features
from peginhole.stages.check import reading as method_for

log = logging.getLogger(__name__)

CONTROLLERS = ("policy", "knowledge")


def make_controller(params: Params, kind: str, source: Path, representation: str,
                    reading: str) -> Any:
    """The controller of an experiment.

    ``policy``: ``source`` is the policy folder or its ``weights.pt``. ``knowledge``:
    ``source`` is the saved model (``models/<rep>.npz``) for the default reading, or
    the feature table to rebuild the model from under the literal reading.
    """
    method = method_for(params, reading)
    if kind == "policy":
        folder = source.parent if source.suffix == ".pt" else source
        return PolicyController(folder, params.control)
    if kind != "knowledge":
        raise ParamsError("--controller", "value", f"one of {CONTROLLERS}", repr(kind))
    if reading == "default":
        model = SkillModel.load(source.with_suffix(""))
    else:
        table = read_features(source, representation)
        model = build_model(table, representation, params.align, params.models, method,
                            params.parts.depth_m)[1]
    return KnowledgeController(model, method, params.control)


def summarise(name: str, episodes: pd.DataFrame, diameter: float) -> dict[str, Any]:
    """The metrics of one experiment."""
    n, k = len(episodes), int(episodes["success"].sum())
    low, high = wilson_interval(k, n)
    ok = episodes[episodes["success"]]
    reasons = episodes["failure_reason"].fillna("none")
    return {"experiment": name, "peg_diameter_m": diameter, "n_episodes": n, "successes": k,
            "success_rate": k / n if n else 0.0, "wilson_low": low, "wilson_high": high,
            "mean_steps_to_success": float(ok["steps"].mean()) if len(ok) else None,
            "failure_reasons": {r: int(c) for r, c in reasons[reasons != "none"]
                                .value_counts().items()}}


def run_evaluate(params: Params, name: str, kind: str, source: Path, representation: str,
                 diameter: float, reading: str, out: Path, metrics: Path) -> dict[str, Any]:
    """Evaluate one experiment and write its results and metrics."""
    controller = make_controller(params, kind, source, representation, reading)
    states = evaluation_states(params.base.seed, params.eval.n_episodes, params.task_space)
    env_kwargs = {"peg_diameter": diameter, "clearance": params.parts.clearance_m,
                  "depth": params.parts.depth_m, "peg_length": params.parts.peg_length_m,
                  "sim": params.sim, "control": params.control}
    episodes, traj = evaluate(controller, states, env_kwargs, workers=params.eval.workers or None,
                              trajectories=True)
    summary = summarise(name, episodes, diameter)
    write_results(out, episodes, traj)
    with atomic_file(metrics) as tmp:
        tmp.write_text(json.dumps(summary, indent=2) + "\n")
    log.info("evaluate: %s: %.1f%% success [%.1f, %.1f] of %d", name,
             100 * summary["success_rate"], 100 * summary["wilson_low"],
             100 * summary["wilson_high"], summary["n_episodes"])
    return summary
