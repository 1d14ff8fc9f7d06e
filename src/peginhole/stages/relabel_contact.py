"""Stage ``relabel_contact``: one DAgger dataset of the ``dagger_datasets`` table, as Parquet.

The ``train.seeds`` policies of the dataset's ``base`` (``models/policies/<base>``,
trained by ``train_contact``) drive the peg in the cell (impedance control,
``pose_wrench`` observations) from ``contact_augment.n_starts`` states of the
``contact-dagger`` training stream (a part of its own per dataset), under errors drawn
per roll-out as for ``contact_rollout`` (from streams of the dataset's own), on the
evaluation's engine; the contact skill of ``models/contact`` labels every visited
observation. The dataset is the base's rows followed by these
(:func:`peginhole.evaluation.contact_datasets.dagger_dataset`); control steps at the
control rate. Columns :data:`peginhole.schemas.BC_CONTACT_DATASET`. The policy folder
and the base's file must be named after the entry's ``base`` (as ``dvc.yaml`` wires
them), so that a hand-run command cannot pair one dataset with another's policies.
"""

from __future__ import annotations

import dataclasses
import logging
from pathlib import Path

import pandas as pd

from peginhole import schemas
from peginhole.artifacts import atomic_file, read_table
from peginhole.bc.datasets import CONTROL_STEPS, write_bc_table
from peginhole.config import ControlMode, ObsMode, Params
from peginhole.errors import InputError
from peginhole.evaluation.contact_datasets import dagger_dataset
from peginhole.evaluation.controllers import policy_controllers
from peginhole.evaluation.executors import open_eval_executor
from peginhole.evaluation.states import draw_states
from peginhole.skill.contact import CONTACT_READING, load_contact_skill

log = logging.getLogger(__name__)


def run_relabel_contact(params: Params, name: str, models_dir: Path, policies: Path,
                        base: Path, out: Path) -> pd.DataFrame:
    """Write the DAgger dataset ``dagger_datasets.<name>`` to the Parquet file ``out``:
    the rows of ``base`` (the base dataset's Parquet file) and the roll-outs of the
    policies in ``policies`` (``seed_<k>`` folders) labelled by the contact skill of
    ``models_dir``."""
    d = params.dagger_datasets[name]
    a = params.contact_augment
    for path, what in ((Path(policies), "the policy folder"), (Path(base).with_suffix(""),
                                                               "the dataset file")):
        if path.name != d.base:  # dvc.yaml wires both from the entry's base
            raise InputError(path, "name", f"{what} of dagger_datasets.{name}.base = "
                             f"{d.base!r}", path.name)
    table = read_table(base, schemas.BC_CONTACT_DATASET, finite=schemas.BC_CONTACT_DATASET)
    drivers = [c.controller for c in policy_controllers(params, policies)]
    skill = load_contact_skill(models_dir, params.method_for(CONTACT_READING),
                               params.contact_skill, params.control)
    cell = dataclasses.replace(params.cell(ControlMode.IMPEDANCE), obs_mode=ObsMode.POSE_WRENCH)
    states = draw_states(params.base.seed, "contact-dagger", a.n_starts, params.task_space,
                         part=name)
    with open_eval_executor(params.eval) as pool:  # the results do not depend on it
        df = dagger_dataset(skill, drivers, table, states, cell, a, params.base.seed, name,
                            pool)
    what = (f"{name}: {d.base}'s rows and {a.n_starts} roll-outs of its {len(drivers)} "
            "policies, labelled by the contact skill (DAgger)")
    with atomic_file(out) as tmp:
        write_bc_table(df, tmp, params.sim.control_rate_hz, CONTROL_STEPS, what)
    log.info("relabel_contact: %s: %d pairs (%d of %s, %d from %d policy roll-outs)",
             name, len(df), len(table), d.base, len(df) - len(table), a.n_starts)
    return df
