"""The controllers of an experiment, from its table entry and its artefacts.

Policy experiments give one controller per trained seed (``<policies>/seed_<k>``);
skill experiments one knowledge or trajectory controller on the model
``<models>/<representation>`` of their reading; the contact skill from its folder
(:func:`peginhole.skill.contact.load_contact_skill`); the scripted reference and the
force strategies are built for the cell they run in (they know the mating depth).
Shared by the evaluate and robustness stages.
"""

from __future__ import annotations

from pathlib import Path

from peginhole.config import Cell, ControllerKind, ExperimentParams, Params
from peginhole.errors import InputError
from peginhole.evaluation.seeds import SeededController


def experiment_controllers(params: Params, e: ExperimentParams, cell: Cell,
                           models: Path | None = None, policies: Path | None = None
                           ) -> list[SeededController]:
    """The seeded controllers of experiment ``e`` in ``cell`` (seed 0 when unseeded).

    Raises
    ------
    InputError
        If the artefact the controller needs was not given or is missing.
    """
    if e.controller == ControllerKind.POLICY:
        return policy_controllers(params, policies)
    if e.controller == ControllerKind.SCRIPTED:
        from peginhole.control.scripted import ScriptedController

        return [SeededController(0, ScriptedController(depth_m=cell.parts.depth_m))]
    if e.controller == ControllerKind.STRATEGY:
        from peginhole.control.force_strategies import strategy_controller

        return [SeededController(0, strategy_controller(e.strategy, cell.parts.depth_m,
                                                               cell.parts.peg_radius_m))]
    from peginhole.skill.model import SkillModel

    if models is None:
        raise InputError("--models", "option", "the model folder of a skill experiment",
                         "none")
    if e.controller == ControllerKind.CONTACT:
        from peginhole.control.contact_controller import ContactController
        from peginhole.skill.contact import CONTACT_READING, load_contact_skill

        skill = load_contact_skill(models, params.method_for(CONTACT_READING),
                                   params.contact_skill, params.control)
        return [SeededController(0, ContactController(skill))]
    model = SkillModel.load(models / e.representation.value)
    method = params.method_for(e.reading)
    if e.controller == ControllerKind.KNOWLEDGE:
        from peginhole.control.knowledge_controller import KnowledgeController

        return [SeededController(0, KnowledgeController(model, method, params.control))]
    from peginhole.control.trajectory_controller import TrajectoryController

    return [SeededController(0, TrajectoryController(model, method, params.control))]


def model_folder(models_root: Path, e: ExperimentParams) -> Path | None:
    """Where experiment ``e``'s models are under ``models_root`` (``models``): the contact
    skill's in ``contact``, a skill's in its reading's folder, none for the others."""
    if e.controller == ControllerKind.CONTACT:
        return models_root / "contact"
    return models_root / e.reading if e.reading else None


def policy_controllers(params: Params, policies: Path | None) -> list[SeededController]:
    """The ``train.seeds`` policies of the folder ``policies`` (``seed_<k>/weights.pt``).

    Raises
    ------
    InputError
        No folder given, or a seed's weights missing.
    """
    from peginhole.bc.policy import PolicyController

    if policies is None:
        raise InputError("--policies", "option", "the policy folder of a policy experiment",
                         "none")
    folders = [policies / f"seed_{k}" for k in range(params.train.seeds)]
    for f in folders:
        if not (f / "weights.pt").exists():
            raise InputError(f, "weights.pt", "a policy of every seed 0.."
                             f"{params.train.seeds - 1} (run the train stage)", "no such file")
    return [SeededController(k, PolicyController(f, params.control))
            for k, f in enumerate(folders)]
