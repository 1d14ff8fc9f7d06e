"""The controllers of an experiment, from its table entry and its artefacts.

Policy experiments give one controller per trained seed (``<policies>/seed_<k>``);
skill experiments one knowledge or trajectory controller on the model
``<models>/<representation>`` of their reading; the scripted reference needs nothing.
Shared by the evaluate and robustness stages.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from peginhole.config import Controller, ExperimentParams, Params
from peginhole.errors import InputError


def experiment_controllers(params: Params, e: ExperimentParams, models: Path | None = None,
                           policies: Path | None = None) -> list[tuple[int, Any]]:
    """``(seed, controller)`` pairs of experiment ``e`` (seed 0 for unseeded controllers).

    Raises
    ------
    InputError
        If the artefact the controller needs was not given or is missing.
    """
    if e.controller == Controller.POLICY:
        from peginhole.bc.policy import PolicyController

        if policies is None:
            raise InputError("--policies", "option", "the policy folder of a policy "
                             "experiment", "none")
        folders = [policies / f"seed_{k}" for k in range(params.train.seeds)]
        for f in folders:
            if not (f / "weights.pt").exists():
                raise InputError(f, "weights.pt", "a policy of every seed 0.."
                                 f"{params.train.seeds - 1} (run the train stage)", "no such file")
        return [(k, PolicyController(f, params.control)) for k, f in enumerate(folders)]
    if e.controller == Controller.SCRIPTED:
        from peginhole.sim.scripted import ScriptedController

        return [(0, ScriptedController())]
    from peginhole.skill.model import SkillModel

    if models is None:
        raise InputError("--models", "option", "the model folder of a skill experiment",
                         "none")
    model = SkillModel.load(models / e.representation.value)
    method = params.method_for(e.reading)
    if e.controller == Controller.KNOWLEDGE:
        from peginhole.control.knowledge_controller import KnowledgeController

        return [(0, KnowledgeController(model, method, params.control))]
    from peginhole.control.trajectory_controller import TrajectoryController

    return [(0, TrajectoryController(model, method, params.control))]
