"""Sections of the evaluation: the experiments table, the roll-out engine, the robustness
study and the report."""

from __future__ import annotations

import re
from dataclasses import dataclass

from peginhole.config.choices import (
    ClaimKind,
    ControllerKind,
    ControlMode,
    Executor,
    ForceStrategy,
    ObsMode,
    Representation,
)
from peginhole.config.loader import Section, count, param

NAME = re.compile(r"^[a-z][a-z0-9_]*$")
"""Table keys become file and stage names."""


@dataclass(frozen=True)
class ExperimentParams(Section):
    """One evaluated experiment (a row of the report).

    ``experiment`` is the paper's name (``exp_1`` … ``exp_5``, ``gen_1``, ``gen_2``, or
    ``scripted``; an experiment of your own takes a name of its own, lower case); the
    table key adds the variant (``exp_4_trajectory``, ``exp_1_literal``). ``dataset``
    (policy controllers only) names the policies; ``representation`` and ``reading``
    the skill model (null for the scripted one). ``cell`` changes the nominal cell for
    this experiment: dotted keys of :class:`~peginhole.config.cell.Cell` and their
    values (SI units of the field), e.g. ``{parts.peg_diameter_m: 0.010}``.
    ``obs_mode`` is what the controller observes (``pose_wrench`` for the contact
    rows); ``strategy`` names the force-guided strategy of a ``strategy`` controller.
    """

    experiment: str = param(check=lambda v: NAME.match(v) is not None,
                            expected="a lower-case name")
    controller: ControllerKind = param()
    description: str = param(check=lambda v: v.strip() != "", expected="a description")
    dataset: str | None = None
    representation: Representation | None = None
    reading: str | None = None
    cell: dict[str, float] = param(factory=dict)
    obs_mode: ObsMode = ObsMode.POSE
    strategy: ForceStrategy | None = None


GROUP_CONTROLLERS = {
    "policy": (ControllerKind.POLICY,),
    "skill": (ControllerKind.KNOWLEDGE, ControllerKind.TRAJECTORY),
    "contact": (ControllerKind.CONTACT,),
    "reference": (ControllerKind.SCRIPTED, ControllerKind.STRATEGY),
}
"""Experiments are grouped by what their controller is built from (one evaluate stage
template per group in dvc.yaml): trained policies, skill models, the contact skill's
models, nothing."""


@dataclass(frozen=True)
class ExperimentsTable(Section):
    """The experiments, by group (see :data:`GROUP_CONTROLLERS`)."""

    policy: dict[str, ExperimentParams] = param(factory=dict)
    skill: dict[str, ExperimentParams] = param(factory=dict)
    contact: dict[str, ExperimentParams] = param(factory=dict)
    reference: dict[str, ExperimentParams] = param(factory=dict)

    def items(self) -> list[tuple[str, str, ExperimentParams]]:
        """``(group, key, experiment)`` for every experiment, in table order."""
        return [(g, k, e) for g in GROUP_CONTROLLERS for k, e in getattr(self, g).items()]

    def names(self) -> list[str]:
        """Every experiment key, in table order."""
        return [k for _, k, _ in self.items()]

    def get(self, key: str) -> ExperimentParams:
        for _, k, e in self.items():
            if k == key:
                return e
        raise KeyError(key)

    def group_of(self, key: str) -> str:
        for g, k, _ in self.items():
            if k == key:
                return g
        raise KeyError(key)


def _modes(v: tuple[ControlMode, ...]) -> bool:
    return len(v) >= 1 and len(set(v)) == len(v)


@dataclass(frozen=True)
class EvalParams(Section):
    """Evaluation in PyBullet: the control modes, episodes per experiment, the engine.

    Every experiment is evaluated under each of ``control_modes``; ``headline_mode``
    is the mode of the report's headline and of the robustness study, for the reason
    ``headline_reason`` gives.
    """

    control_modes: tuple[ControlMode, ...] = param(
        (ControlMode.IMPEDANCE, ControlMode.POSITION), _modes,
        "a non-empty list of distinct control modes")
    headline_mode: ControlMode = param(ControlMode.IMPEDANCE,
                                       lambda v, s: v in s.control_modes,
                                       "one of eval.control_modes")
    headline_reason: str = param("the paper's real robot ran under impedance control, and "
                                 "a Panda inserts under Cartesian impedance",
                                 lambda v: v.strip() != "", "a reason")
    n_episodes: int = param(500, count(1), "an integer >= 1")
    workers: int = param(0, count(0), "an integer >= 0 (0: all cores)")
    executor: Executor = Executor.PROCESS
    scheduler: str | None = param(None, lambda v: v != "",
                                  "a Dask scheduler address (tcp://host:port) or null")


_CONTACT_ROWS = ("exp_1", "exp_4", "scripted", "exp_6", "exp_6_dart", "exp_6_skill",
                 "exp_6_naive", "tap_and_step", "spiral", "tilted")
_WRENCH_ROWS = ("exp_6", "exp_6_skill", "exp_6_naive", "tap_and_step", "spiral", "tilted")
_FORCE_ROWS = ("exp_1", "exp_3", "exp_4", "scripted", *_WRENCH_ROWS)
_CELL_ROWS = ("exp_1", "exp_3", "exp_4", "scripted")
ROBUSTNESS_CONTROLLERS = ("exp_1", "exp_3", "exp_4", "scripted", "exp_6", "exp_6_dart",
                          "exp_6_skill", "exp_6_naive", "tap_and_step", "spiral", "tilted")
ROBUSTNESS_FACTORS = {
    "errors.hole_lateral_m": (0.0, 0.00025, 0.0005, 0.001, 0.0015, 0.002),
    "errors.hole_uniform_m": (0.0, 0.001),
    "errors.hole_tilt_rad": (0.0, 0.017453292519943295, 0.03490658503988659,
                             0.05235987755982989),
    "errors.state_bias_pos_m+errors.state_noise_pos_m": (0.0, 0.0001, 0.0002, 0.0003),
    "sensor.noise_force_n": (0.0, 0.25, 0.5),
    "sensor.bias_force_n": (0.0, 1.0, 2.0),
    "sensor.window_s": (0.005, 0.01, 0.02),
    "sim.damping_ratio": (0.7, 1.0, 2.0),
    "parts.clearance_m": (0.0001, 0.0002, 0.0004, 0.0008),
    "sim.friction": (0.3, 0.6, 0.9),
    "parts.peg_diameter_m": (0.010, 0.015, 0.020),
}
"""The default study's factors and levels (params.yaml writes them out)."""
ROBUSTNESS_FACTOR_CONTROLLERS = {
    **dict.fromkeys(("errors.hole_lateral_m", "errors.hole_uniform_m", "errors.hole_tilt_rad",
                     "errors.state_bias_pos_m+errors.state_noise_pos_m"), _CONTACT_ROWS),
    **dict.fromkeys(("sensor.noise_force_n", "sensor.bias_force_n"), _WRENCH_ROWS),
    **dict.fromkeys(("sensor.window_s", "sim.damping_ratio"), _FORCE_ROWS),
    **dict.fromkeys(("parts.clearance_m", "sim.friction", "parts.peg_diameter_m"), _CELL_ROWS),
}
"""Which controllers run which factor: the contact rows (with EXP_6 before its DAgger
round, the ablation) the perception errors, the rows
that read the wrench the sensor's noise and bias (the force limit reads the noise-free
force), every row the limit can stop the filter and the damping, the 0.2 rows the parts
and friction."""


@dataclass(frozen=True)
class RobustnessParams(Section):
    """The robustness study: each factor varied alone from the nominal cell.

    ``controllers`` are keys of ``experiments``; a policy experiment of ``every_seed``
    contributes every trained seed, the states of a point divided among them (so the
    pooled rate covers the seeds at ``n_episodes`` episodes), the others their seed 0 on
    every state. ``factors`` maps a dotted key of the cell
    (:class:`~peginhole.config.cell.Cell`, e.g. ``parts.clearance_m``; or keys joined by
    ``+`` that move together) to its levels, in the SI unit of that field;
    ``factor_controllers`` names, for a factor, the controllers that run it (default:
    all of ``controllers``). ``compare`` maps a controller to those it is tested against,
    paired, at every level of every factor both run. The study runs under
    ``eval.headline_mode``.
    """

    controllers: tuple[str, ...] = param(ROBUSTNESS_CONTROLLERS, lambda v: len(v) >= 1,
                                         "at least one experiment")
    every_seed: tuple[str, ...] = param(("exp_1", "exp_3", "exp_6", "exp_6_dart", "exp_6_naive"),
                                        lambda v, s: set(v) <= set(s.controllers),
                                        "keys of robustness.controllers")
    n_episodes: int = param(200, count(1), "an integer >= 1")
    factors: dict[str, tuple[float, ...]] = param(
        factory=lambda: dict(ROBUSTNESS_FACTORS), check=lambda v: all(len(x) for x in v.values()),
        expected="at least one level per factor")
    factor_controllers: dict[str, tuple[str, ...]] = param(
        factory=lambda: dict(ROBUSTNESS_FACTOR_CONTROLLERS))
    compare: dict[str, tuple[str, ...]] = param(
        factory=lambda: {"exp_6": ("exp_6_dart", "exp_6_naive", "tap_and_step", "spiral",
                                   "tilted", "exp_1")})

    def controllers_of(self, factor: str) -> tuple[str, ...]:
        """The controllers that run ``factor``: its ``factor_controllers`` entry, else all."""
        return self.factor_controllers.get(factor, self.controllers)


@dataclass(frozen=True)
class ClaimParams(Section):
    """One claim of the paper about two experiments: ``a`` beats ``b``, or they are the same.

    ``margin`` (a difference of success rates, fixed before the run) gives the claim a
    size where the paper does: ``better`` by at most ``margin`` ("only slightly"), or
    ``same`` to within ``±margin``. The report's verdict says the direction and, with a
    margin, the size (docs/evaluation.md).
    """

    a: str
    b: str
    kind: ClaimKind
    text: str = param(check=lambda v: v.strip() != "", expected="the claim in words")
    margin: float | None = param(None, lambda v: 0 < v < 1,
                                 "a difference of success rates in (0, 1), or null")


@dataclass(frozen=True)
class ReportParams(Section):
    """What the report shows: the paper's claims, the figures' experiments, the ranking.

    ``unranked`` experiments are left out of the ranking (the generalisation rows, the
    scripted reference); ``rollouts`` and ``generalisation`` name the experiments of
    the roll-out figures (the paper's Figs. 10 and 12), ``contact_rollouts`` those of the
    contact skill's figure (roll-outs under a hole-pose error); ``notes`` say what a row tests
    (and does not), printed under the tables. ``metrics`` are the experiments whose
    headline rate is a DVC metric (``reports/metrics.json``, what ``dvc exp show``
    compares; few, so that the table fits a terminal); every rate is in
    ``reports/success_table.json``. Empty: every experiment.
    """

    claims: tuple[ClaimParams, ...] = ()
    metrics: tuple[str, ...] = ()
    unranked: tuple[str, ...] = ()
    rollouts: tuple[str, ...] = ()
    generalisation: tuple[str, ...] = ()
    contact_rollouts: tuple[str, ...] = ()
    notes: dict[str, str] = param(factory=dict)
