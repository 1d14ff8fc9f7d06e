"""Stage ``augment``: the BC datasets of SPEC §4 (EXP_1, EXP_2, EXP_3), as Parquet.

``exp_1.parquet`` from the geometric skill model, ``exp_2.parquet`` from the Cartesian
one (closed-loop knowledge-action roll-outs from ``augment.n_starts`` seeded
task-space states, plus noisy copies), ``exp_3.parquet`` naive from the
demonstrations (state, increment at the control rate), and ``exp_1_literal.parquet``
from the geometric model under the paper-literal reading. Columns: ``start_id, step,
copy``, the 7 state and the 6 action columns.
"""

from __future__ import annotations

import logging
from pathlib import Path

from peginhole import schemas
from peginhole.artifacts import atomic_files, read_table, write_table
from peginhole.bc.datasets import knowledge_dataset, naive_dataset
from peginhole.config import Params
from peginhole.seeding import rng_for
from peginhole.skill.build import build_model
from peginhole.skill.model import SkillModel
from peginhole.stages.align import read_features
from peginhole.task_space import peg_pose, sample_task_space

log = logging.getLogger(__name__)

KNOWLEDGE = {"exp_1": "geometric", "exp_2": "cartesian"}
LITERAL = {"exp_1_literal": "geometric"}
"""Datasets from the paper-literal reading (SPEC §4a), rebuilt from the features."""


def control_stride(params: Params) -> int:
    """Demonstration frames per control step (capture rate x control period), >= 1."""
    period = params.sim.substeps * params.sim.time_step_s
    return max(1, round(params.demos.rate_hz * period))


def run_augment(params: Params, models_dir: Path, poses: Path, features_dir: Path,
                out: Path) -> None:
    """Write the BC datasets into folder ``out`` (EXP_1..EXP_3 and the literal EXP_1)."""
    a = params.augment
    R0, p0 = peg_pose(sample_task_space(rng_for(params.base.seed, "augment-starts"),
                                        a.n_starts, params.task_space))
    stop = -(params.parts.depth_m - params.check.depth_tolerance_m)
    tables = {}
    for name, rep in KNOWLEDGE.items():
        model = SkillModel.load(models_dir / rep)
        tables[name] = knowledge_dataset(
            model, R0, p0, params.method, params.control, a.max_steps, stop, a.noisy_copies,
            a.noise_pos_m, a.noise_rot_rad, rng_for(params.base.seed, "augment-noise", name))
    literal = params.method.literal()
    for name, rep in LITERAL.items():
        features = read_features(features_dir / f"{rep}.parquet", rep)
        model = build_model(features, rep, params.align, params.models, literal,
                            params.parts.depth_m)[1]
        tables[name] = knowledge_dataset(
            model, R0, p0, literal, params.control, a.max_steps, stop, a.noisy_copies,
            a.noise_pos_m, a.noise_rot_rad, rng_for(params.base.seed, "augment-noise", name))
    table = read_table(poses, schemas.POSES, finite=("frame", *schemas.PEG_POSE))
    tables["exp_3"] = naive_dataset(table, control_stride(params), params.control)
    with atomic_files(out) as tmp:
        for name, df in tables.items():
            write_table(df, tmp / f"{name}.parquet")
            log.info("augment: %s: %d pairs", name, len(df))
