"""Errors a user can cause, each naming the file, the field and what was expected."""

from __future__ import annotations

from pathlib import Path


class PegInHoleError(Exception):
    """Base class of the errors the CLI reports without a traceback."""


class InputError(PegInHoleError, ValueError):
    """Bad input data.

    Parameters
    ----------
    source : str or Path
        The file (or folder) the bad value was read from.
    field : str
        The column, row, key or body that is wrong, e.g. ``"column 'time', row 17"``.
    expected : str
        What was expected there.
    found : str, optional
        What was found instead.
    """

    def __init__(self, source: str | Path, field: str, expected: str, found: str | None = None):
        self.source = str(source)
        self.field = field
        self.expected = expected
        self.found = found
        message = f"{self.source}: {field}: expected {expected}"
        if found is not None:
            message += f", found {found}"
        super().__init__(message)


class ParamsError(InputError):
    """A parameter in ``params.yaml`` is missing or out of range."""
