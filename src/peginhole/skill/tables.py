"""Reading and writing the tables of the skill path: features and aligned sets.

Shared by the stages that produce and consume them (``align``, ``models``,
``model_figures``, ``augment``), so that no stage imports another.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from peginhole import schemas
from peginhole.artifacts import read_table
from peginhole.errors import InputError
from peginhole.skill.alignment import AlignedSet
from peginhole.skill.representations import columns_of

MIN_DEMOS = 2
MIN_FRAMES = 2
PATHS_FILE = "paths.parquet"
ALIGNMENT_FILE = "alignment.json"


def read_features(path: Path, representation: str) -> pd.DataFrame:
    """Read and validate one feature table (``data/features/<representation>.parquet``)."""
    columns = columns_of(representation)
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


def read_aligned(path: Path, representation: str, n_basis: int) -> AlignedSet:
    """Read an aligned table back into an :class:`AlignedSet` (no paths or distances)."""
    columns = columns_of(representation)
    table = read_table(path, ("demo", "phase", *columns), finite=("phase", *columns))
    names = sorted(table["demo"].unique())
    if len(names) < MIN_DEMOS:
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


def read_paths(path: Path) -> pd.DataFrame:
    """The warping paths ``representation, demo, frame, ref_frame`` of an alignment."""
    return read_table(path, ("representation", "demo", "frame", "ref_frame"),
                      finite=("frame", "ref_frame"))
