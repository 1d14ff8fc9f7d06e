"""Test set-up for the roll-out engine tests, importable by their worker processes.

* :func:`env_kwargs_for_this_env`: a bridge, only while ``sim/env.py`` on this branch
  lags the params (its rewrite is on another branch): the environment reads
  ``sim.success_tolerance_m``, which ``SimParams`` no longer has, and its
  constructor does not take the ``success`` and ``cell`` keyword arguments that
  :func:`peginhole.sim.setup.env_kwargs` passes. The bridge drops the keyword
  arguments the constructor does not take and hands it a ``SimParams`` with the
  tolerance (``success.depth_tolerance_m``); it changes nothing once the
  environment takes them (then the constructor takes every keyword and does not
  read the old field).
* :class:`MarkingController`: the scripted controller, writing the pid of every
  process it runs in into a folder, so a test knows the roll-outs have started and
  which processes ran them.
* :func:`main`: the ``peginhole`` CLI with both in place of the real ones, for the
  interruption tests (``python tests/sim_compat.py MARK_DIR --params ... evaluate``).
"""

from __future__ import annotations

import dataclasses
import inspect
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np

from peginhole.config import SimParams
from peginhole.sim import env as env_module
from peginhole.sim.scripted import ScriptedController


@dataclasses.dataclass(frozen=True)
class _SimWithTolerance(SimParams):
    """``SimParams`` with the success tolerance the environment of this branch reads."""

    success_tolerance_m: float = 0.0005


def _env_lags_params() -> bool:
    return ("success_tolerance_m" in inspect.getsource(env_module)
            and not any(f.name == "success_tolerance_m" for f in dataclasses.fields(SimParams)))


def env_kwargs_for_this_env(kwargs: dict[str, Any]) -> dict[str, Any]:
    """``kwargs`` as the environment of this branch takes them (see the module doc)."""
    if not _env_lags_params():
        return dict(kwargs)
    accepted = inspect.signature(env_module.PegInHoleEnv).parameters
    out = {k: v for k, v in kwargs.items() if k in accepted}
    success = kwargs.get("success")
    tolerance = success.depth_tolerance_m if success is not None else 0.0005
    sim = kwargs.get("sim") or SimParams()
    out["sim"] = _SimWithTolerance(**dataclasses.asdict(sim), success_tolerance_m=tolerance)
    return out


@dataclasses.dataclass(frozen=True)
class MarkingController:
    """:class:`ScriptedController`, touching ``<folder>/<pid>`` in every process it runs in."""

    folder: str
    inner: ScriptedController = dataclasses.field(default_factory=ScriptedController)

    def reset(self) -> None:
        Path(self.folder, str(os.getpid())).touch()
        self.inner.reset()

    def __call__(self, state: np.ndarray) -> np.ndarray:
        return self.inner(state)


def main(argv: list[str]) -> None:
    """``main(["MARK_DIR", *peginhole_args])``: the CLI with the bridge and the marker."""
    import peginhole.stages.evaluate as stage
    from peginhole.cli import app

    folder, *args = argv
    real_kwargs = stage.env_kwargs
    stage.env_kwargs = lambda *a, **k: env_kwargs_for_this_env(real_kwargs(*a, **k))
    stage.experiment_controllers = lambda *a, **k: [(0, MarkingController(folder))]
    app(args, prog_name="peginhole")


if __name__ == "__main__":
    import sim_compat  # the classes by their importable name, not __main__'s

    sim_compat.main(sys.argv[1:])
