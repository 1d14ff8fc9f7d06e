"""Reading any supported capture file: format detection by content, and dispatch."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from peginhole.capture import c3d, motive, nexus, project
from peginhole.capture.common import MarkerCapture
from peginhole.errors import InputError

FORMATS = ("c3d", "motive", "nexus", "project")
"""The capture formats, in the order :func:`detect_format` tries them."""
_DESCRIPTIONS = {
    "c3d": "c3d (byte 2 = 0x50)",
    "motive": "motive (first cell 'Format Version')",
    "nexus": "nexus (a line 'Trajectories', 'Devices', ...)",
    "project": "project (header 'frame,time,...')",
}
_READERS: dict[str, Callable[[Path], MarkerCapture]] = {
    "c3d": c3d.read_c3d,
    "motive": motive.read_motive,
    "nexus": nexus.read_nexus,
    "project": project.read_project,
}
_HEAD_BYTES = 1 << 16
_HEAD_LINES = 50


def detect_format(path: Path) -> str:
    """The format of a capture file, from its content (the file name plays no part).

    C3D: byte 2 is 0x50 in a binary header; Motive: the first cell is ``Format
    Version``; Nexus: one of the first lines is exactly a block name (``Trajectories``,
    ``Devices``, ``Model Outputs``, ...); project: the header starts ``frame,time``.

    Raises
    ------
    InputError
        Naming the formats tried, when none matches.
    """
    path = Path(path)
    try:
        with path.open("rb") as fh:
            head = fh.read(_HEAD_BYTES)
    except FileNotFoundError:
        raise InputError(path, "file", "an existing capture file", "no such file") from None
    except IsADirectoryError:
        raise InputError(path, "file", "a capture file", "a folder") from None
    if c3d.is_c3d(head):
        return "c3d"
    text = head.decode("utf-8-sig", errors="replace")
    lines = text.splitlines()[:_HEAD_LINES]
    first = lines[0] if lines else ""
    if motive.is_motive(first):
        return "motive"
    if nexus.is_nexus(lines):
        return "nexus"
    if project.is_project(first):
        return "project"
    raise InputError(path, "format", "one of the formats "
                     + ", ".join(_DESCRIPTIONS[f] for f in FORMATS),
                     f"none of them; the file starts {head[:24]!r}")


def read_capture(path: Path, format: str = "auto") -> MarkerCapture:
    """Read the marker trajectories of a motion-capture file.

    Parameters
    ----------
    path : the file.
    format : ``"auto"`` (detected from the content, see :func:`detect_format`) or one
        of :data:`FORMATS`: ``"c3d"`` (through ezc3d), ``"motive"`` (OptiTrack Motive CSV
        1.21-1.23), ``"nexus"`` (Vicon Nexus CSV, its ``Trajectories`` block) or
        ``"project"`` (the project's raw ``demo_*.csv`` schema).

    Returns
    -------
    MarkerCapture
        ``points (F, M, 3)`` in metres, NaN where a marker was not seen.

    Labels are the file's: Vicon ``Subject:Marker`` and C3D point labels as written;
    Motive ``Marker`` names as written and ``Rigid Body Marker`` names prefixed with
    ``Rigid Body Marker:`` (Motive repeats names across the two types); the project's
    ``<body>_<marker>``. A label repeated within a file gets ``#2``, ``#3``, ...

    Raises
    ------
    InputError
        An unknown format (naming those tried), a file cut short, frame times not
        evenly spaced, unknown units, or no marker data; each naming the file and field.
    """
    if format == "auto":
        format = detect_format(path)
    if format not in _READERS:
        raise InputError(path, "format", f"one of {['auto', *FORMATS]}", repr(format))
    return _READERS[format](Path(path))
