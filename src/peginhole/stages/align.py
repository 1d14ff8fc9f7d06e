"""Stage ``align``: DTW-aligned, resampled demonstration sets, per reading (dvc.yaml).

For one reading (``readings`` of params.yaml) writes ``geometric.parquet`` (``demo,
phase, x, z, alpha, beta``) and ``cartesian.parquet`` (``demo, phase, px … rz``) in SI
units, ``alignment.json`` (the reference demonstration, the DTW distance's columns and
standardisation, pairwise DTW distances) and ``paths.parquet`` (``representation,
demo, frame, ref_frame``: the warping paths).
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import pandas as pd

from peginhole.artifacts import atomic_dir, write_table
from peginhole.config import Params
from peginhole.skill.build import build_aligned
from peginhole.skill.representations import NAMES, columns_of
from peginhole.skill.tables import ALIGNMENT_FILE, PATHS_FILE, aligned_table, read_features

log = logging.getLogger(__name__)


def run_align(params: Params, reading: str, features_dir: Path, out: Path) -> None:
    """Align both representations' features of ``features_dir`` into the folder ``out``."""
    method = params.method_for(reading)
    tables, meta, paths = {}, {"reading": reading}, []
    for name in NAMES:
        columns = columns_of(name)
        table = read_features(features_dir / f"{name}.parquet", name)
        aligned = build_aligned(table, name, params.align, method)
        tables[name] = aligned_table(aligned, columns)
        meta[name] = {
            "reference": aligned.names[aligned.reference],
            "demos": aligned.names,
            "distance_columns": [c for c, d in zip(columns, aligned.distance_dims,
                                                   strict=True) if d],
            "center": dict(zip(columns, aligned.center.tolist(), strict=True)),
            "scale": dict(zip(columns, aligned.scale.tolist(), strict=True)),
            "metric": params.align.metric.value,
            "dtw_distances": aligned.distances.round(6).tolist(),
        }
        for demo, path in zip(aligned.names, aligned.paths, strict=True):
            paths.append(pd.DataFrame({"representation": name, "demo": demo,
                                       "frame": path[:, 0], "ref_frame": path[:, 1]}))
        log.info("align: %s reading, %s: %d demonstrations onto %s", reading, name,
                 len(aligned.names), meta[name]["reference"])
    with atomic_dir(out) as tmp:
        for name, table in tables.items():
            write_table(table, tmp / f"{name}.parquet")
        write_table(pd.concat(paths, ignore_index=True), tmp / PATHS_FILE)
        (tmp / ALIGNMENT_FILE).write_text(json.dumps(meta, indent=2) + "\n")
