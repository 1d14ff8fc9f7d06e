"""Stage ``models``: a ProMP and time-stage model per representation.

Reads the aligned sets and writes ``<representation>.npz`` + ``<representation>.json``
(:class:`peginhole.skill.model.SkillModel`, format version in the JSON).
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from peginhole.artifacts import atomic_files, read_table
from peginhole.config import Params
from peginhole.errors import InputError
from peginhole.skill.alignment import AlignedSet
from peginhole.skill.model import SkillModel, fit_skill_model
from peginhole.skill.representations import REPRESENTATIONS

log = logging.getLogger(__name__)


def read_aligned(path: Path, representation: str, n_basis: int) -> AlignedSet:
    """Read an aligned table back into an :class:`AlignedSet` (no paths or distances)."""
    columns = REPRESENTATIONS[representation].columns
    table = read_table(path, ("demo", "phase", *columns), finite=("phase", *columns))
    names = sorted(table["demo"].unique())
    if len(names) < 2:
        raise InputError(path, "column 'demo'", "at least 2 demonstrations for a ProMP",
                         str(len(names)))
    groups = [table[table["demo"] == n].sort_values("phase") for n in names]
    lengths = {len(g) for g in groups}
    if len(lengths) != 1:
        raise InputError(path, "column 'phase'", "the same phase grid for every demonstration",
                         f"lengths {sorted(lengths)}")
    phase = groups[0]["phase"].to_numpy()
    if len(phase) < n_basis:
        raise InputError(path, "column 'phase'",
                         f"at least models.n_basis={n_basis} points per demonstration",
                         str(len(phase)))
    if not all(np.array_equal(g["phase"].to_numpy(), phase) for g in groups):
        raise InputError(path, "column 'phase'", "the same phase grid for every demonstration",
                         "differing grids")
    Y = np.stack([g[list(columns)].to_numpy(dtype=float) for g in groups])
    D = len(columns)
    return AlignedSet(names, phase, Y, 0, np.zeros(D), np.ones(D), np.ones(D, bool),
                      np.zeros((len(names), len(names))), [])


def run_models(params: Params, aligned_dir: Path, out: Path) -> dict[str, SkillModel]:
    """Fit and save both representations' models into folder ``out``."""
    fitted = {}
    for name in REPRESENTATIONS:
        aligned = read_aligned(aligned_dir / f"{name}.parquet", name, params.models.n_basis)
        fitted[name] = fit_skill_model(aligned, name, params.models, params.method,
                                       params.parts.depth_m)
        log.info("models: %s: %d stages", name, fitted[name].n_stages)
    with atomic_files(out) as tmp:
        for name, model in fitted.items():
            model.save(tmp / name)
    return fitted
