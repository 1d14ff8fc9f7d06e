"""The seeded initial states of the evaluation, each set its own stream of ``base.seed``.

``evaluation`` states are what the reported tables are measured on; ``robustness``
states those of every robustness point; ``validation`` states are for every choice
made by looking at roll-outs (gains, thresholds, strategy parameters), so that no
evaluation state is ever used to choose anything (docs/evaluation.md);
``contact-augment`` states are the starts of the contact skill's training roll-outs,
``contact-dagger`` states those of the policies' roll-outs that DAgger relabels (one
subset per DAgger dataset: ``draw_states(..., part=name)``).
Each set's episodes are also reset with seeds of their own (:func:`episode_base_seed`).
"""

from __future__ import annotations

import numpy as np

from peginhole.config import TaskSpaceParams
from peginhole.seeding import rng_for
from peginhole.task_space import peg_pose, policy_state, sample_task_space

STREAMS = {"evaluation": "evaluation-states", "robustness": "robustness-states",
           "validation": "validation-states", "contact-augment": "contact-augment-states",
           "contact-dagger": "contact-dagger-states"}
"""Set name → the name of its random stream."""


def _stream(which: str, part: str | None) -> tuple[str, ...]:
    """The keys of set ``which``'s stream, or of its named ``part``."""
    return (STREAMS[which],) if part is None else (STREAMS[which], part)


def episode_base_seed(seed: int, which: str, part: str | None = None) -> int:
    """The base of set ``which``'s per-episode reset seeds
    (:func:`peginhole.evaluation.runner.episode_seed`), from a stream of its own (with
    ``part``, of that named part of the set).

    Within a set every controller's episode ``i`` gets the same seed (the same
    perception errors and noise: paired comparisons); two sets never share an episode's
    draws, so a choice made on validation episodes, or a policy trained on the contact
    roll-outs, never sees the error directions and noise of an evaluation episode.
    """
    return int(rng_for(seed, "episodes", *_stream(which, part)).integers(2**63 - 1))


def draw_states(seed: int, which: str, n: int, space: TaskSpaceParams,
                part: str | None = None) -> np.ndarray:
    """The seeded initial states ``(n, 7)`` (tip m, quaternion x, y, z, w) of set ``which``;
    with ``part``, of that named part of the set (a stream of its own)."""
    R, p = peg_pose(sample_task_space(rng_for(seed, *_stream(which, part)), n, space))
    return policy_state(R, p)
