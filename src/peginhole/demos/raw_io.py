"""Raw demonstration files: one marker CSV per demonstration (schema in the README).

Columns: ``frame`` (int, from 0), ``time`` (s, strictly increasing), then for every
marker of every body in ``rigid_bodies.json`` the three columns
``<body>_<marker>_x``, ``_y``, ``_z`` in metres, in the capture frame; an empty
cell (NaN) means the marker was not seen in that frame.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd

from peginhole.demos.rigid_bodies import RigidBody
from peginhole.errors import InputError

DEMO_GLOB = "demo_*.csv"
RIGID_BODIES_FILE = "rigid_bodies.json"
TRUTH_FILE = "truth.parquet"

MM_RATIO_RANGE = (500.0, 2000.0)
"""Observed over defined marker spacing in this range means millimetres, not metres."""

LAYOUT_TOLERANCE = 0.1
"""Relative mismatch of marker spacing to the definition that is rejected."""


class RawDemo(NamedTuple):
    """One raw demonstration: ``time (F,)`` s and ``{body: (F, M, 3)}`` marker readings, m."""

    name: str
    time: np.ndarray
    markers: dict[str, np.ndarray]


def write_raw_demo(path: Path, time: np.ndarray, markers: dict[str, np.ndarray],
                   bodies: dict[str, RigidBody]) -> None:
    """Write one demonstration in the raw schema (micrometre resolution)."""
    cols: dict[str, np.ndarray] = {"frame": np.arange(len(time)), "time": time}
    for name, body in bodies.items():
        flat = markers[name].reshape(len(time), -1)
        for j, col in enumerate(body.columns()):
            cols[col] = flat[:, j]
    pd.DataFrame(cols).to_csv(path, index=False, float_format="%.6f")


def list_raw_demos(folder: Path) -> list[Path]:
    """The demonstration CSVs of a raw folder, sorted by name; at least one."""
    files = sorted(Path(folder).glob(DEMO_GLOB))
    if not files:
        raise InputError(folder, "files", f"demonstration CSVs named {DEMO_GLOB}", "none")
    return files


def _median_spacing(points: np.ndarray) -> float:
    i, j = np.triu_indices(points.shape[-2], 1)
    return float(np.nanmedian(np.linalg.norm(points[..., i, :] - points[..., j, :], axis=-1)))


def read_raw_demo(path: Path, bodies: dict[str, RigidBody]) -> RawDemo:
    """Read and validate one raw CSV against the rigid-body definitions.

    Raises
    ------
    InputError
        Naming the file and the column or row: a missing column, a non-numeric or
        missing time, non-increasing timestamps, coordinates in millimetres, or marker
        spacing that does not match the definition.
    """
    path = Path(path)
    try:
        df = pd.read_csv(path)
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError) as err:
        raise InputError(path, "file", "a readable CSV", str(err).splitlines()[0]) from None
    required = ["time", *(c for b in bodies.values() for c in b.columns())]
    for col in required:
        if col not in df.columns:
            close = [c for c in df.columns if c.lower() == col.lower()]
            hint = f"columns {list(df.columns)[:8]}..." if not close else f"column {close[0]!r}"
            raise InputError(path, f"column {col!r}", "a column of that name", hint)
    numeric = df[required].apply(pd.to_numeric, errors="coerce")
    for col in required:
        bad = numeric[col].isna() & df[col].notna()
        if bad.any():
            row = int(np.flatnonzero(bad.to_numpy())[0])
            raise InputError(path, f"column {col!r}, row {row}", "a number",
                             repr(df[col].iloc[row]))
    time = numeric["time"].to_numpy(dtype=float)
    markers = {name: numeric[body.columns()].to_numpy(dtype=float, copy=True)
               .reshape(len(time), -1, 3) for name, body in bodies.items()}
    return validate_raw_demo(path, path.stem, time, markers, bodies)


def _csv_body_field(name: str) -> str:
    return f"columns {name}_*"


def validate_raw_demo(
    source: str | Path,
    name: str,
    time: np.ndarray,
    markers: dict[str, np.ndarray],
    bodies: dict[str, RigidBody],
    time_field: str = "column 'time'",
    body_field: Callable[[str], str] = _csv_body_field,
) -> RawDemo:
    """Check one demonstration against the rigid-body definitions; return it as a RawDemo.

    The checks every raw demonstration passes, whichever file it came from: at least 2
    frames, finite and strictly increasing timestamps, and per body some finite
    reading, coordinates in metres and a marker spacing matching the definition.

    Parameters
    ----------
    source : the file the data came from (named in the errors).
    name : the demonstration's name.
    time : (F,) capture time, s.
    markers : ``{body: (F, M, 3)}`` marker positions, m, in the marker order of
        ``bodies``; readings with a non-finite coordinate become NaN (unseen) in the
        returned copy.
    time_field, body_field : how the errors name the timestamps (followed by
        ``", row N"``) and the readings of a body.

    Raises
    ------
    InputError
        Naming ``source`` and the field.
    """
    time = np.asarray(time, dtype=float)
    if len(time) < 2:
        raise InputError(source, "rows", "at least 2 frames", str(len(time)))
    if not np.all(np.isfinite(time)):
        row = int(np.flatnonzero(~np.isfinite(time))[0])
        raise InputError(source, f"{time_field}, row {row}", "a finite timestamp", "NaN")
    step = np.diff(time)
    if np.any(step <= 0):
        row = int(np.flatnonzero(step <= 0)[0]) + 1
        raise InputError(source, f"{time_field}, row {row}",
                         f"timestamps increasing (after {time[row - 1]!r})", repr(time[row]))
    checked = {}
    for body_name, body in bodies.items():
        m = np.array(markers[body_name], dtype=float)
        if m.shape != (len(time), len(body.marker_names), 3):
            raise InputError(source, body_field(body_name),
                             f"readings of shape {(len(time), len(body.marker_names), 3)}",
                             f"shape {m.shape}")
        m[~np.all(np.isfinite(m), axis=2)] = np.nan
        if np.all(np.isnan(m)):
            raise InputError(source, body_field(body_name),
                             f"readings of the {body_name} markers", "no finite value")
        ratio = _median_spacing(m) / _median_spacing(body.points)
        if MM_RATIO_RANGE[0] <= ratio <= MM_RATIO_RANGE[1]:
            raise InputError(source, body_field(body_name),
                             "marker coordinates in metres",
                             f"spacing {ratio:.0f} times the rigid-body definition "
                             "(millimetres?)")
        if abs(ratio - 1.0) > LAYOUT_TOLERANCE:
            raise InputError(source, body_field(body_name),
                             "marker spacing matching the rigid-body definition",
                             f"a median spacing {ratio:.3g} times the definition's")
        checked[body_name] = m
    return RawDemo(name, time, checked)
