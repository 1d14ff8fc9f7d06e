"""Stage ``models``: ProMP and time-stage models per representation, per reading.

Reads the aligned sets of one reading and writes ``<representation>.npz`` +
``<representation>.json`` (:class:`peginhole.skill.model.SkillModel`, format version in
the JSON) into ``models/<reading>/``.
"""

from __future__ import annotations

import logging
from pathlib import Path

from peginhole.artifacts import atomic_dir
from peginhole.config import Params
from peginhole.skill.model import SkillModel, fit_skill_model
from peginhole.skill.representations import NAMES
from peginhole.skill.tables import read_aligned

log = logging.getLogger(__name__)


def run_models(params: Params, reading: str, aligned_dir: Path, out: Path
               ) -> dict[str, SkillModel]:
    """Fit and save both representations' models of one reading into the folder ``out``."""
    method = params.method_for(reading)
    fitted = {}
    for name in NAMES:
        aligned = read_aligned(aligned_dir / f"{name}.parquet", name, params.models.n_basis)
        fitted[name] = fit_skill_model(aligned, name, params.models, method,
                                       params.parts.depth_m,
                                       params.features.cartesian_rotation.value)
        log.info("models: %s reading, %s: %d stages", reading, name, fitted[name].n_stages)
    with atomic_dir(out) as tmp:
        for name, model in fitted.items():
            model.save(tmp / name)
    return fitted
