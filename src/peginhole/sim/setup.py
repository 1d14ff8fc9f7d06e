"""Environment keyword arguments of an evaluation, from the params in one place.

The evaluate and robustness stages build their environments here, so a cell is the
same wherever it is evaluated; a robustness point overrides one factor.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from peginhole.config import ControlMode, Params


def env_kwargs(params: Params, peg_diameter_m: float, mode: ControlMode | str,
               **overrides: Any) -> dict[str, Any]:
    """Keyword arguments of :class:`peginhole.sim.env.PegInHoleEnv`.

    ``overrides``: ``clearance`` (m, diametral), ``friction`` or ``damping_ratio`` (of
    ``sim``), or any field of the ``cell`` section (perception errors), for one
    robustness point.
    """
    sim_changes = {"controller": ControlMode(mode)}
    for key in ("friction", "damping_ratio"):
        if key in overrides:
            sim_changes[key] = overrides.pop(key)
    cell = dataclasses.asdict(params.cell)
    clearance = overrides.pop("clearance", params.parts.clearance_m)
    for key, value in overrides.items():
        if key not in cell:
            raise KeyError(f"env_kwargs: unknown override {key!r}")
        cell[key] = value
    return {"peg_diameter": peg_diameter_m, "clearance": clearance,
            "depth": params.parts.depth_m, "peg_length": params.parts.peg_length_m,
            "sim": dataclasses.replace(params.sim, **sim_changes), "control": params.control,
            "success": params.success, **cell}
