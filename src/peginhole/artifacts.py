"""Artefact I/O: atomic outputs and validated reads of Parquet tables.

A stage writes every output into a temporary sibling path and renames it into place
only when the whole stage has succeeded, so a failed stage leaves no partial
artefact behind.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from peginhole.errors import InputError


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    elif path.exists() or path.is_symlink():
        path.unlink()


@contextlib.contextmanager
def atomic_dir(target: str | Path) -> Iterator[Path]:
    """Yield an empty temporary folder that replaces ``target`` on success.

    On an exception the temporary folder is deleted and ``target`` is left as it was.
    """
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.tmp-", dir=target.parent))
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = target.with_name(f".{target.name}.old-{os.getpid()}")
    if target.exists() or target.is_symlink():
        os.replace(target, old)
    os.replace(tmp, target)
    if old.exists() or old.is_symlink():
        _remove(old)


@contextlib.contextmanager
def atomic_files(folder: str | Path) -> Iterator[Path]:
    """Yield a temporary folder whose files are moved into ``folder`` on success.

    For stages whose outputs are single files in a folder that holds other files too
    (DVC keeps a ``.gitignore`` there): each file replaces its namesake atomically,
    other files in ``folder`` are left alone. On an exception nothing is moved.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".tmp-", dir=folder))
    try:
        yield tmp
        for f in sorted(tmp.iterdir()):
            os.replace(f, folder / f.name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


@contextlib.contextmanager
def atomic_file(target: str | Path) -> Iterator[Path]:
    """Yield a temporary file path (next to ``target``) that replaces ``target`` on success."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(prefix=f".{target.name}.tmp-", dir=target.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.replace(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)


def read_table(
    path: str | Path, columns: Sequence[str], finite: Sequence[str] = ()
) -> pd.DataFrame:
    """Read a Parquet table, checking that ``columns`` exist and ``finite`` have no NaN/inf.

    Raises
    ------
    InputError
        Naming the file and the first missing column or the first bad row.
    """
    path = Path(path)
    if not path.exists():
        raise InputError(path, "file", "an existing Parquet file (run the upstream stage)",
                         "no such file")
    try:
        df = pd.read_parquet(path)
    except Exception as err:  # pyarrow raises several unrelated types for corrupt files
        raise InputError(path, "file", "a readable Parquet file",
                         f"{type(err).__name__}: {err}") from None
    for col in columns:
        if col not in df.columns:
            raise InputError(path, f"column {col!r}", "a column of that name",
                             f"columns {list(df.columns)}")
    for col in finite:
        values = pd.to_numeric(df[col], errors="coerce").to_numpy(dtype=float)
        bad = ~np.isfinite(values)
        if bad.any():
            row = int(np.flatnonzero(bad)[0])
            value = df[col].iloc[row]
            raise InputError(path, f"column {col!r}, row {row}", "a finite number",
                             repr(value.item() if isinstance(value, np.generic) else value))
    if df.empty:
        raise InputError(path, "rows", "at least one row", "an empty table")
    return df


def write_table(df: pd.DataFrame, path: Path) -> None:
    """Write a Parquet table (no index)."""
    df.to_parquet(path, index=False)
