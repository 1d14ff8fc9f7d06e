"""Stage ``check``: closed-loop kinematic check of the knowledge action, both readings.

For each representation and for the project's reading (``params.method``) and the
paper-literal one (``MethodParams.literal``), rebuild the aligned set and the model
from the features in memory, roll the knowledge action out from
``check.n_states`` seeded task-space states (perfect tracking, no contact) and write
the counts to a metrics JSON.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any

from peginhole.artifacts import atomic_file
from peginhole.config import MethodParams, Params
from peginhole.control.kinematic import kinematic_rollout
from peginhole.seeding import rng_for
from peginhole.skill.build import build_model
from peginhole.skill.representations import REPRESENTATIONS
from peginhole.stages.align import read_features
from peginhole.task_space import peg_pose, sample_task_space

log = logging.getLogger(__name__)

READINGS = ("default", "literal")


def reading(params: Params, name: str) -> MethodParams:
    """The method switches of a named reading."""
    return params.method if name == "default" else params.method.literal()


def check_one(params: Params, features_dir: Path, representation: str,
              reading_name: str) -> dict[str, Any]:
    """Kinematic check of one representation under one reading; a summary dict."""
    method = reading(params, reading_name)
    table = read_features(features_dir / f"{representation}.parquet", representation)
    _, model = build_model(table, representation, params.align, params.models, method,
                           params.parts.depth_m)
    R0, p0 = peg_pose(sample_task_space(rng_for(params.base.seed, "check"),
                                        params.check.n_states, params.task_space))
    result = kinematic_rollout(model, R0, p0, method, params.control, params.check,
                               params.parts)
    summary = result.summary() | {"n_stages": model.n_stages}
    log.info("check: %s, %s reading: %.1f%% clean insertions, %.1f%% misaligned entries",
             representation, reading_name, 100 * summary["clean_insertion_rate"],
             100 * summary["misaligned_entry_rate"])
    return summary


def run_check(params: Params, features_dir: Path, out: Path,
              readings: tuple[str, ...] = READINGS) -> dict[str, Any]:
    """Check every representation under ``readings``; write the metrics JSON ``out``."""
    metrics = {rep: {r: check_one(params, features_dir, rep, r) for r in readings}
               for rep in REPRESENTATIONS}
    with atomic_file(out) as tmp:
        tmp.write_text(json.dumps(metrics, indent=2) + "\n")
    return metrics
