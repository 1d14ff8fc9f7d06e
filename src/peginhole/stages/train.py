"""Stage ``train``: one BC policy per dataset (expanded over EXP_1..EXP_3 in dvc.yaml).

Writes ``weights.pt`` (state dict with the normalisation), ``policy.pt``
(TorchScript), ``policy.json`` (architecture, format version) and ``curve.csv``
(training and validation loss per epoch, a DVC plot).
"""

from __future__ import annotations

import logging
from pathlib import Path

import pandas as pd

from peginhole.artifacts import atomic_files, read_table
from peginhole.bc.datasets import ACTION_COLUMNS, STATE_COLUMNS
from peginhole.bc.policy import save_policy, train_policy
from peginhole.config import Params
from peginhole.errors import InputError

log = logging.getLogger(__name__)


def run_train(params: Params, dataset: Path, out: Path) -> None:
    """Train on ``dataset`` and write the policy files into folder ``out``."""
    columns = (*STATE_COLUMNS, *ACTION_COLUMNS)
    table = read_table(dataset, columns, finite=columns)
    if len(table) < 10:
        raise InputError(dataset, "rows", "at least 10 (state, action) pairs", str(len(table)))
    policy, curve = train_policy(table[list(STATE_COLUMNS)].to_numpy(),
                                 table[list(ACTION_COLUMNS)].to_numpy(), params.train,
                                 params.base.seed)
    with atomic_files(out) as tmp:
        save_policy(policy, tmp, params.train)
        pd.DataFrame(curve).to_csv(tmp / "curve.csv", index=False)
    best = min(c["val_loss"] for c in curve)
    log.info("train: %s: %d epochs, best validation MSE %.4g (standardised)", dataset.name,
             len(curve), best)
