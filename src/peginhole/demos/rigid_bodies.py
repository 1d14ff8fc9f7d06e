"""Rigid-body definitions: marker coordinates of each part in its body frame.

File format (``rigid_bodies.json``, metres)::

    {"units": "m",
     "bodies": {"peg":  {"markers": {"m1": [x, y, z], ...}},
                "hole": {"markers": {"m1": [x, y, z], ...}}}}

The peg's body frame is P and the hole's is H (docs/conventions.md). Raw CSV columns are named
``<body>_<marker>_<axis>``, e.g. ``peg_m1_x``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from peginhole.errors import InputError
from peginhole.maths.rigid_fit import MIN_MARKERS, layout_rank_ratio

BODIES = ("peg", "hole")
AXES = ("x", "y", "z")


@dataclass(frozen=True)
class RigidBody:
    """One part: marker names and their coordinates ``(M, 3)`` in the body frame, m."""

    name: str
    marker_names: tuple[str, ...]
    points: np.ndarray

    def columns(self) -> list[str]:
        """Raw CSV columns of this body's markers, marker-major."""
        return [f"{self.name}_{m}_{a}" for m in self.marker_names for a in AXES]


def square_layout(side: float, z: float) -> np.ndarray:
    """Four markers in a square of ``side`` m at height ``z`` m, ``(4, 3)``."""
    h = 0.5 * side
    return np.array([[h, h, z], [-h, h, z], [-h, -h, z], [h, -h, z]])


def validate_body(body: RigidBody, source: str | Path, min_rank_ratio: float = 0.05) -> None:
    """Raise :class:`InputError` unless the layout has >= 3 finite, non-collinear markers."""
    field = f"bodies.{body.name}.markers"
    if len(body.marker_names) < MIN_MARKERS:
        raise InputError(source, field, f"at least {MIN_MARKERS} markers",
                         f"{len(body.marker_names)}")
    if body.points.shape != (len(body.marker_names), 3) or not np.all(np.isfinite(body.points)):
        raise InputError(source, field, "finite [x, y, z] coordinates for every marker",
                         f"array of shape {body.points.shape}")
    ratio = layout_rank_ratio(body.points)
    if ratio < min_rank_ratio:
        raise InputError(source, field,
                         f"a non-collinear marker layout (spread ratio >= {min_rank_ratio})",
                         f"collinear markers (spread ratio {ratio:.2g})")


def write_rigid_bodies(path: Path, bodies: dict[str, RigidBody]) -> None:
    """Write the definition file (metres)."""
    doc = {
        "units": "m",
        "bodies": {
            name: {"markers": {m: [float(c) for c in pt]
                               for m, pt in zip(b.marker_names, b.points, strict=True)}}
            for name, b in bodies.items()
        },
    }
    path.write_text(json.dumps(doc, indent=2) + "\n")


def read_rigid_bodies(path: Path, min_rank_ratio: float = 0.05) -> dict[str, RigidBody]:
    """Read and validate a definition file; both ``peg`` and ``hole`` must be defined."""
    try:
        doc = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise InputError(path, "file", "a rigid-body definition file", "no such file") from None
    except json.JSONDecodeError as err:
        raise InputError(path, "syntax", "valid JSON", str(err)) from None
    if not isinstance(doc, dict) or doc.get("units") != "m":
        found = repr(doc.get("units")) if isinstance(doc, dict) else type(doc).__name__
        raise InputError(path, "units", "'m' (marker coordinates in metres)", found)
    bodies_doc = doc.get("bodies")
    if not isinstance(bodies_doc, dict):
        raise InputError(path, "bodies", "a mapping of body names to definitions",
                         repr(bodies_doc))
    bodies = {}
    for name in BODIES:
        markers = (bodies_doc.get(name) or {}).get("markers") if isinstance(
            bodies_doc.get(name), dict) else None
        if not isinstance(markers, dict):
            raise InputError(path, f"bodies.{name}.markers",
                             "a mapping of marker names to [x, y, z]", repr(markers))
        try:
            points = np.array([list(map(float, v)) for v in markers.values()], dtype=float)
        except (TypeError, ValueError):
            raise InputError(path, f"bodies.{name}.markers", "numeric [x, y, z] lists",
                             repr(markers)) from None
        body = RigidBody(name, tuple(markers), points.reshape(-1, 3) if points.size else
                         np.zeros((0, 3)))
        validate_body(body, path, min_rank_ratio)
        bodies[name] = body
    return bodies
