"""Sections of behavioural cloning: the datasets table and training."""

from __future__ import annotations

from dataclasses import dataclass

from peginhole.config.choices import Labels, Representation
from peginhole.config.loader import Section, count, param


@dataclass(frozen=True)
class DatasetParams(Section):
    """One BC dataset of ``augment``: its labels, and the skill model they come from.

    ``representation`` and ``reading`` name the skill model: the knowledge action's
    model for ``knowledge`` labels, the model whose time stages give the target phases
    for the demonstration labels.
    """

    labels: Labels
    representation: Representation
    reading: str


CONTACT_LABELS = (Labels.CONTACT_ROLLOUT, Labels.DEMO_FULL_STEP, Labels.DEMO_PER_FRAME)


@dataclass(frozen=True)
class ContactDatasetParams(Section):
    """One BC dataset of the contact path (``augment_contact``), from the contact
    demonstrations: ``contact_rollout`` (the contact skill rolled out in the cell under
    sampled errors, ``contact_augment``: EXP_6), ``demo_full_step`` (the contact
    demonstrations' frames, each labelled with a full step along the demonstrated path:
    EXP_6's naive twin) or ``demo_per_frame`` (their increments one control period on,
    at the person's pace). Every row carries the wrench, so its policies observe
    ``pose_wrench``."""

    labels: Labels = param(check=lambda v: v in CONTACT_LABELS,
                           expected="contact_rollout, demo_full_step or demo_per_frame")


@dataclass(frozen=True)
class DaggerDatasetParams(Section):
    """One BC dataset of on-policy relabelling (DAgger, Ross et al. 2011; stage
    ``relabel_contact``): the ``train.seeds`` policies trained on the dataset ``base``
    (a ``contact_rollout`` dataset, or an earlier DAgger dataset for a further round)
    drive the peg in the cell from ``contact_augment.n_starts`` training-stream states of
    this dataset's own, under errors drawn per roll-out as for ``contact_rollout``, and
    the contact skill labels every state they visit. The dataset is ``base``'s rows and
    these (the aggregation); its policies observe ``pose_wrench``."""

    base: str


@dataclass(frozen=True)
class TrainParams(Section):
    """The BC MLP and its training to convergence (the paper: 6 layers of 100 units).

    One rule for every dataset (docs/method.md § Policy): the validation loss on whole
    held-out roll-outs or demonstrations (``val_fraction`` of them) every
    ``eval_every`` steps; the learning rate halved after ``plateau_steps`` steps without
    an improvement of ``min_improvement`` (relative), training stopped after
    ``patience`` such steps or at the ceiling ``max_gradient_steps``; the best
    checkpoint kept. ``seeds`` policies per dataset, seeded ``0 .. seeds-1`` under
    ``base.seed``.
    """

    hidden_layers: int = param(6, count(1), "an integer >= 1")
    hidden_units: int = param(100, count(1), "an integer >= 1")
    learning_rate: float = param(1e-3, lambda v: 0 < v < 1, "a learning rate in (0, 1)")
    batch_size: int = param(512, count(1), "an integer >= 1")
    eval_every: int = param(200, count(1), "an integer >= 1 (steps)")
    min_improvement: float = param(0.01, lambda v: 0 <= v < 1,
                                   "a relative improvement in [0, 1)")
    plateau_steps: int = param(2000, lambda v, s: v >= s.eval_every,
                               "an integer >= eval_every (steps)")
    patience: int = param(6000, lambda v, s: v >= s.plateau_steps,
                          "an integer >= plateau_steps (steps)")
    max_gradient_steps: int = param(60000, lambda v, s: v >= s.patience,
                                    "an integer >= patience (steps)")
    val_fraction: float = param(0.1, lambda v: 0 < v < 0.5,
                                "a fraction of the roll-outs or demonstrations in (0, 0.5)")
    seeds: int = param(5, count(1), "an integer >= 1")
    workers: int = param(0, count(0), "an integer >= 0 (0: one process per seed)")
