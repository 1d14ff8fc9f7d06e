"""From feature tables to aligned sets and skill models, in memory.

The ``align`` and ``models`` stages go through these functions (per reading); tests
and benchmarks use them to build a model without files.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from peginhole.config import AlignParams, MethodParams, ModelsParams
from peginhole.skill.alignment import AlignedSet, align_demonstrations
from peginhole.skill.model import SkillModel, fit_skill_model
from peginhole.skill.representations import columns_of, representation


def demo_sequences(table: pd.DataFrame, columns: tuple[str, ...]
                   ) -> tuple[list[str], list[np.ndarray]]:
    """Per-demonstration arrays ``(T_i, D)`` of ``columns``, in frame order."""
    names, seqs = [], []
    for name, d in table.groupby("demo", sort=True):
        names.append(str(name))
        seqs.append(d.sort_values("frame")[list(columns)].to_numpy(dtype=float))
    return names, seqs


def distance_dims(name: str, method: MethodParams) -> np.ndarray:
    """Dimensions in the DTW distance: all but α unless ``method.use_alpha``."""
    rep = representation(name)
    dims = np.ones(len(rep.columns), bool)
    if rep.alpha_index is not None and not method.use_alpha:
        dims[rep.alpha_index] = False
    return dims


def build_aligned(table: pd.DataFrame, name: str, align: AlignParams,
                  method: MethodParams) -> AlignedSet:
    """DTW-align the demonstrations of a feature table in the representation ``name``."""
    names, seqs = demo_sequences(table, columns_of(name))
    return align_demonstrations(names, seqs, distance_dims(name, method),
                                align.n_points, align.metric)


def build_model(table: pd.DataFrame, name: str, align: AlignParams,
                models: ModelsParams, method: MethodParams, depth: float,
                encoding: str | None = None) -> tuple[AlignedSet, SkillModel]:
    """Align, then fit the skill model (``encoding``: of the Cartesian features)."""
    aligned = build_aligned(table, name, align, method)
    return aligned, fit_skill_model(aligned, name, models, method, depth, encoding)
