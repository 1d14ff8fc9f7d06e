"""Stage ``align``: DTW-aligned, resampled demonstration sets, one per representation.

Writes ``geometric.parquet`` (``demo, phase, x, z, alpha, beta``) and
``cartesian.parquet`` (``demo, phase, px … rz``) in SI units, ``alignment.json`` (the
reference demonstration, the DTW distance's columns and standardisation, pairwise
DTW distances) and ``paths.parquet`` (``representation, demo, frame, ref_frame``:
the warping paths).
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import pandas as pd

from peginhole import schemas
from peginhole.artifacts import atomic_files, read_table, write_table
from peginhole.config import Params
from peginhole.errors import InputError
from peginhole.skill.alignment import AlignedSet
from peginhole.skill.build import build_aligned
from peginhole.skill.representations import REPRESENTATIONS

log = logging.getLogger(__name__)

ALIGNMENT_FILE = "alignment.json"
PATHS_FILE = "paths.parquet"
MIN_DEMOS = 2
MIN_FRAMES = 2


def read_features(path: Path, representation: str) -> pd.DataFrame:
    """Read and validate one feature table for alignment."""
    columns = REPRESENTATIONS[representation].columns
    table = read_table(path, (*schemas.KEYS, *columns), finite=("frame", *columns))
    counts = table.groupby("demo").size()
    if len(counts) < MIN_DEMOS:
        raise InputError(path, "column 'demo'",
                         f"at least {MIN_DEMOS} demonstrations (a ProMP needs a distribution)",
                         f"{len(counts)}")
    short = counts[counts < MIN_FRAMES]
    if len(short):
        raise InputError(path, f"demo {short.index[0]!r}", f"at least {MIN_FRAMES} frames",
                         str(int(short.iloc[0])))
    return table


def aligned_table(aligned: AlignedSet, columns: tuple[str, ...]) -> pd.DataFrame:
    """Long table ``demo, phase, <columns>`` of an aligned set."""
    N, T, _ = aligned.Y.shape
    df = pd.DataFrame(aligned.Y.reshape(N * T, -1), columns=list(columns))
    df.insert(0, "phase", np.tile(aligned.phase, N))
    df.insert(0, "demo", np.repeat(aligned.names, T))
    return df


def run_align(params: Params, features_dir: Path, out: Path) -> None:
    """Align both representations' features of ``features_dir`` into folder ``out``."""
    tables, meta, paths = {}, {}, []
    for name, rep in REPRESENTATIONS.items():
        table = read_features(features_dir / f"{name}.parquet", name)
        aligned = build_aligned(table, name, params.align, params.method)
        tables[name] = aligned_table(aligned, rep.columns)
        meta[name] = {
            "reference": aligned.names[aligned.reference],
            "demos": aligned.names,
            "distance_columns": [c for c, d in zip(rep.columns, aligned.distance_dims,
                                                   strict=True) if d],
            "center": dict(zip(rep.columns, aligned.center.tolist(), strict=True)),
            "scale": dict(zip(rep.columns, aligned.scale.tolist(), strict=True)),
            "metric": params.align.metric,
            "dtw_distances": aligned.distances.round(6).tolist(),
        }
        for demo, path in zip(aligned.names, aligned.paths, strict=True):
            paths.append(pd.DataFrame({"representation": name, "demo": demo,
                                       "frame": path[:, 0], "ref_frame": path[:, 1]}))
        log.info("align: %s: %d demonstrations onto %s", name, len(aligned.names),
                 meta[name]["reference"])
    with atomic_files(out) as tmp:
        for name, table in tables.items():
            write_table(table, tmp / f"{name}.parquet")
        write_table(pd.concat(paths, ignore_index=True), tmp / PATHS_FILE)
        (tmp / ALIGNMENT_FILE).write_text(json.dumps(meta, indent=2) + "\n")
