"""URDF assets built at run time from the part geometry: the hole block and the peg.

The hole block's base link is the hole frame H: the top face is ``z = 0`` and the
blind bore of radius ``R_h`` and depth ``d`` runs down the z axis. The bore's wall is
a ring of ``n_segments`` boxes in one link, each with its inner face tangent to the
bore circle: a convex peg then touches flat faces exactly at ``R_h``, and wide boxes
may overlap their neighbours without intruding into the bore (every point of a box
lies at least ``R_h`` out along its own normal). A plate closes the bottom. (A static
concave mesh gave few contact points and unstable tilt results; docs/simulation.md.)

The peg is a cylinder whose link frame is the peg frame P: origin at the centre of
the tip face, z along the axis towards the tip, the body along ``-z``.
"""

from __future__ import annotations

import math
from pathlib import Path


def _box(xyz: tuple[float, float, float], rpy: tuple[float, float, float],
         size: tuple[float, float, float]) -> str:
    x, y, z = xyz
    r, p, yw = rpy
    sx, sy, sz = size
    return (f'    <collision><origin xyz="{x:.9f} {y:.9f} {z:.9f}" '
            f'rpy="{r:.9f} {p:.9f} {yw:.9f}"/><geometry>'
            f'<box size="{sx:.9f} {sy:.9f} {sz:.9f}"/></geometry></collision>\n')


def hole_urdf(hole_radius: float, depth: float, wall: float = 0.03, n_segments: int = 32,
              bottom: float = 0.01) -> str:
    """URDF text of the hole block (static: mass 0), lengths in metres."""
    outer = hole_radius + wall
    width = 2.0 * outer * math.tan(math.pi / n_segments) * 1.05
    shapes = []
    for i in range(n_segments):
        a = 2.0 * math.pi * i / n_segments
        r = hole_radius + 0.5 * wall
        shapes.append(_box((r * math.cos(a), r * math.sin(a), -0.5 * depth), (0.0, 0.0, a),
                           (wall, width, depth)))
    shapes.append(_box((0.0, 0.0, -depth - 0.5 * bottom), (0.0, 0.0, 0.0),
                       (2 * outer, 2 * outer, bottom)))
    visual = (f'    <visual><origin xyz="0 0 {-0.5 * depth:.9f}"/><geometry><cylinder '
              f'radius="{outer:.9f}" length="{depth:.9f}"/></geometry>'
              '<material name="grey"><color rgba="0.6 0.6 0.65 1"/></material></visual>\n')
    return ('<?xml version="1.0"?>\n<robot name="hole">\n  <link name="hole">\n'
            '    <inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" '
            'izz="0"/></inertial>\n' + visual + "".join(shapes) + "  </link>\n</robot>\n")


def peg_urdf(radius: float, length: float, mass: float = 0.05) -> str:
    """URDF text of the peg: a cylinder from the tip (z = 0) back to ``z = -length``."""
    # PyBullet reports a base link's pose at its inertial frame, so the inertial frame is
    # put at the tip (the peg frame) and the inertia taken about it (parallel axes)
    i_axis = 0.5 * mass * radius**2
    i_side = mass * (3 * radius**2 + length**2) / 12.0 + mass * (0.5 * length) ** 2
    geom = f'<geometry><cylinder radius="{radius:.9f}" length="{length:.9f}"/></geometry>'
    origin = f'<origin xyz="0 0 {-0.5 * length:.9f}"/>'
    return ('<?xml version="1.0"?>\n<robot name="peg">\n  <link name="peg">\n'
            f'    <inertial><origin xyz="0 0 0"/><mass value="{mass}"/>'
            f'<inertia ixx="{i_side:.9g}" ixy="0" ixz="0" iyy="{i_side:.9g}" iyz="0" '
            f'izz="{i_axis:.9g}"/></inertial>\n'
            f'    <visual>{origin}{geom}<material name="steel"><color rgba="0.8 0.5 0.2 1"/>'
            '</material></visual>\n'
            f'    <collision>{origin}{geom}</collision>\n  </link>\n</robot>\n')


def write_assets(folder: Path, hole_radius: float, depth: float, peg_radius: float,
                 peg_length: float, n_segments: int = 32) -> tuple[Path, Path]:
    """Write ``hole.urdf`` and ``peg.urdf`` into ``folder``; return their paths."""
    folder.mkdir(parents=True, exist_ok=True)
    hole, peg = folder / "hole.urdf", folder / "peg.urdf"
    hole.write_text(hole_urdf(hole_radius, depth, n_segments=n_segments))
    peg.write_text(peg_urdf(peg_radius, peg_length))
    return hole, peg
