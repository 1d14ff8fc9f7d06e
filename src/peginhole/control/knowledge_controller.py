"""The ProMP-only controllers (EXP_4, EXP_5): the knowledge action at every step."""

from __future__ import annotations

import numpy as np

from peginhole.config import ControlParams, MethodParams
from peginhole.maths import se3
from peginhole.skill.knowledge import knowledge_action
from peginhole.skill.model import SkillModel


class KnowledgeController:
    """State ``(7,)`` → knowledge action ``(6,)``, keeping the last stage as history.

    ``reset()`` forgets the history at the start of an episode; the stage may not fall
    back by more than ``method.max_back`` between steps (docs/readings.md).
    """

    def __init__(self, model: SkillModel, method: MethodParams, control: ControlParams):
        self.model, self.method, self.control = model, method, control
        self.stage = -1

    def reset(self) -> None:
        self.stage = -1

    def __call__(self, state: np.ndarray) -> np.ndarray:
        s = np.asarray(state, dtype=float).reshape(1, 7)
        R = se3.quat_to_matrix(s[:, 3:])
        ka = knowledge_action(self.model, R, s[:, :3].copy(), self.method, self.control,
                              np.array([self.stage]))
        self.stage = int(ka.stage[0])
        return ka.action[0]
