"""All of ``params.yaml``: the sections, the tables, the rules that relate them.

Five tables drive the pipeline's axes (``dvc.yaml`` expands them with ``foreach``):
``readings`` (named overrides of ``method``: the project's reading and the paper read
literally), ``datasets`` (the BC datasets ``augment`` builds), ``contact_datasets``
(``augment_contact``'s), ``dagger_datasets`` (DAgger rounds on them, ``relabel_contact``)
and ``experiments`` (what ``evaluate`` runs, grouped by what the controller is made of).
They have no defaults in code: ``params.yaml`` is the one place they are written.

Where each section is defined:

=====================================================  =================================
``parts``, ``success``, ``sim``, ``control``,          :mod:`peginhole.config.cell`
``errors``, ``sensor`` (the cell)
``task_space``, ``demos``, ``transforms``,             :mod:`peginhole.config.data`
``features``
``touch`` (the contact demonstrations)                 :mod:`peginhole.config.touch`
``method``, ``readings``, ``align``, ``models``,       :mod:`peginhole.config.skill`
``check``, ``augment``
``contact_skill``, ``contact_augment``                 :mod:`peginhole.config.contact`
``datasets``, ``contact_datasets``,                   :mod:`peginhole.config.learning`
``dagger_datasets``, ``train``
``experiments``, ``eval``, ``robustness``, ``report``  :mod:`peginhole.config.evaluation`
=====================================================  =================================
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from peginhole.config.cell import (
    FACTOR_JOIN,
    Cell,
    ControlParams,
    ErrorsParams,
    PartsParams,
    SensorParams,
    SimParams,
    SuccessParams,
    factor_keys,
)
from peginhole.config.choices import ControllerKind, ControlMode, Labels, ObsMode
from peginhole.config.contact import ContactAugmentParams, ContactSkillParams
from peginhole.config.data import DemosParams, FeaturesParams, TaskSpaceParams, TransformsParams
from peginhole.config.evaluation import (
    GROUP_CONTROLLERS,
    NAME,
    EvalParams,
    ExperimentParams,
    ExperimentsTable,
    ReportParams,
    RobustnessParams,
)
from peginhole.config.learning import (
    ContactDatasetParams,
    DaggerDatasetParams,
    DatasetParams,
    TrainParams,
)
from peginhole.config.loader import (
    Invalid,
    Section,
    build,
    param,
    params_error,
    plain,
    read_yaml,
)
from peginhole.config.skill import (
    AlignParams,
    AugmentParams,
    CheckParams,
    MethodOverrides,
    MethodParams,
    ModelsParams,
    apply_overrides,
)
from peginhole.config.touch import TouchSourceParams
from peginhole.errors import ParamsError


@dataclass(frozen=True)
class BaseParams(Section):
    """Project-wide settings: ``seed`` is the one root of every random generator."""

    seed: int = param(20231109, lambda v: v >= 0, "an integer >= 0")


@dataclass(frozen=True)
class Params(Section):
    """All sections of ``params.yaml``."""

    base: BaseParams = param(factory=BaseParams)
    parts: PartsParams = param(factory=PartsParams)
    success: SuccessParams = param(factory=SuccessParams)
    task_space: TaskSpaceParams = param(factory=TaskSpaceParams)
    demos: DemosParams = param(factory=DemosParams)
    touch: TouchSourceParams = param(factory=TouchSourceParams)
    transforms: TransformsParams = param(factory=TransformsParams)
    features: FeaturesParams = param(factory=FeaturesParams)
    method: MethodParams = param(factory=MethodParams)
    readings: dict[str, MethodOverrides] = param(factory=dict)  # type: ignore[valid-type]
    align: AlignParams = param(factory=AlignParams)
    models: ModelsParams = param(factory=ModelsParams)
    control: ControlParams = param(factory=ControlParams)
    check: CheckParams = param(factory=CheckParams)
    sim: SimParams = param(factory=SimParams)
    errors: ErrorsParams = param(factory=ErrorsParams)
    sensor: SensorParams = param(factory=SensorParams)
    augment: AugmentParams = param(factory=AugmentParams)
    contact_skill: ContactSkillParams = param(factory=ContactSkillParams)
    contact_augment: ContactAugmentParams = param(factory=ContactAugmentParams)
    datasets: dict[str, DatasetParams] = param(factory=dict)
    contact_datasets: dict[str, ContactDatasetParams] = param(factory=dict)
    dagger_datasets: dict[str, DaggerDatasetParams] = param(factory=dict)
    train: TrainParams = param(factory=TrainParams)
    experiments: ExperimentsTable = param(factory=ExperimentsTable)
    eval: EvalParams = param(factory=EvalParams)
    robustness: RobustnessParams = param(factory=RobustnessParams)
    report: ReportParams = param(factory=ReportParams)

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.parts.clearance_m > 0:
            raise Invalid("parts.clearance_m", "a diametral clearance in (0, peg_diameter_m) m "
                          "(the demonstrations' parts need a bore the peg fits)",
                          self.parts.clearance_m)
        if self.touch.sensor.rate_hz < self.demos.rate_hz:
            raise Invalid("touch.sensor.rate_hz", f"a rate >= demos.rate_hz = {self.demos.rate_hz}"
                          " Hz (every capture frame averages F/T samples)",
                          self.touch.sensor.rate_hz)
        for name in self.readings:
            _check_name("readings", name)
            if name == "policies":
                raise Invalid(f"readings.{name}", "a name other than 'policies' (models/policies "
                              "holds the trained policies)", name)
            self._method_for(name)
        self._check_dataset_names()
        self._check_dagger_datasets()
        for name, d in self.datasets.items():
            if d.reading not in self.readings:
                raise Invalid(f"datasets.{name}.reading", f"one of the readings "
                              f"{sorted(self.readings)}", d.reading)
        seen: set[str] = set()
        for group, key, e in self.experiments.items():
            where = f"experiments.{group}.{key}"
            _check_name(f"experiments.{group}", key)
            if key in seen:
                raise Invalid(where, "a key used once across the groups", key)
            seen.add(key)
            self._check_experiment(group, where, e)
            self._cell_with(e.cell, f"{where}.cell")
        self._check_keys("robustness.controllers", self.robustness.controllers, seen)
        for factor, levels in self.robustness.factors.items():
            for i, level in enumerate(levels):
                for key in factor.split(FACTOR_JOIN):
                    self._cell_with({key: level}, "robustness.factors", f"[{i}]")
            try:
                factor_keys(factor)
            except Invalid as err:
                raise Invalid(f"robustness.factors.{factor}", err.expected, factor) from None
        for a, others in self.robustness.compare.items():
            self._check_keys("robustness.compare", (a, *others), set(self.robustness.controllers))
        for factor, keys in self.robustness.factor_controllers.items():
            if factor not in self.robustness.factors:
                raise Invalid(f"robustness.factor_controllers.{factor}",
                              "a key of robustness.factors", factor)
            self._check_keys(f"robustness.factor_controllers.{factor}", keys,
                             set(self.robustness.controllers))
        r = self.report
        for name, keys in (("metrics", r.metrics), ("unranked", r.unranked),
                           ("rollouts", r.rollouts),
                           ("generalisation", r.generalisation),
                           ("contact_rollouts", r.contact_rollouts)):
            self._check_keys(f"report.{name}", keys, seen)
        for i, c in enumerate(r.claims):
            self._check_keys(f"report.claims[{i}]", (c.a, c.b), seen)
        self._check_keys("report.notes", tuple(r.notes), seen)

    @property
    def wrench_datasets(self) -> tuple[str, ...]:
        """The datasets whose rows carry the wrench (contact and DAgger datasets): their
        policies observe ``pose_wrench``."""
        return (*self.contact_datasets, *self.dagger_datasets)

    def _check_dataset_names(self) -> None:
        """Every name of the three dataset tables is a name, and used in one of them only
        (each writes ``data/bc/<name>.parquet`` and ``models/policies/<name>/``)."""
        earlier: list[str] = []
        for table in ("datasets", "contact_datasets", "dagger_datasets"):
            for name in getattr(self, table):
                _check_name(table, name)
                if any(name in getattr(self, t) for t in earlier):
                    raise Invalid(f"{table}.{name}", f"a name not in {' or '.join(earlier)} "
                                  "(each writes data/bc/<name>.parquet)", name)
            earlier.append(table)

    def _check_dagger_datasets(self) -> None:
        rollouts = [k for k, d in self.contact_datasets.items()
                    if d.labels == Labels.CONTACT_ROLLOUT]
        earlier: list[str] = []
        for name, d in self.dagger_datasets.items():
            if d.base not in rollouts and d.base not in earlier:
                raise Invalid(f"dagger_datasets.{name}.base", "a contact_rollout dataset of "
                              f"contact_datasets {rollouts} or an earlier key of "
                              f"dagger_datasets {earlier}", d.base)
            earlier.append(name)

    def _check_keys(self, where: str, keys: tuple[str, ...], known: set[str]) -> None:
        for key in keys if known else ():  # checked once there is a table
            if key not in known:
                raise Invalid(where, f"keys of experiments {sorted(known)}", key)

    def _check_experiment(self, group: str, where: str, e: ExperimentParams) -> None:
        allowed = GROUP_CONTROLLERS[group]
        if e.controller not in allowed:
            raise Invalid(f"{where}.controller", "one of " + ", ".join(
                repr(c.value) for c in allowed) + f" (group {group})", e.controller.value)
        wrench = group == "contact" or e.dataset in self.wrench_datasets
        wanted = ObsMode.POSE_WRENCH if wrench else ObsMode.POSE
        if e.obs_mode != wanted and (wrench or e.controller != ControllerKind.STRATEGY):
            raise Invalid(f"{where}.obs_mode", f"{wanted.value!r} (what its controller "
                          f"observes)", e.obs_mode.value)
        if (e.controller == ControllerKind.STRATEGY) != (e.strategy is not None):
            raise Invalid(f"{where}.strategy", "a force strategy for a strategy controller, "
                          "null otherwise", plain(e.strategy))
        if e.controller == ControllerKind.STRATEGY and e.obs_mode != ObsMode.POSE_WRENCH:
            raise Invalid(f"{where}.obs_mode", "'pose_wrench' (a force strategy reads the "
                          "wrench)", e.obs_mode.value)
        if group == "policy":
            if e.dataset in self.wrench_datasets:
                if e.representation is not None or e.reading is not None:
                    raise Invalid(f"{where}.representation", "null (a contact dataset's "
                                  "policies use the contact skill's models)",
                                  plain(e.representation))
                return
            if e.dataset not in self.datasets:
                raise Invalid(f"{where}.dataset", f"one of the datasets "
                              f"{sorted([*self.datasets, *self.wrench_datasets])}", e.dataset)
            d = self.datasets[e.dataset]
            for key in ("representation", "reading"):
                if getattr(e, key) != getattr(d, key):
                    raise Invalid(f"{where}.{key}", f"{plain(getattr(d, key))!r} (the {key} "
                                  f"of dataset {e.dataset})", getattr(e, key))
            return
        if e.dataset is not None:
            raise Invalid(f"{where}.dataset", "null (only policy experiments have one)",
                          e.dataset)
        if group == "contact":
            for key in ("representation", "reading"):
                if getattr(e, key) is not None:
                    raise Invalid(f"{where}.{key}", "null (the contact skill's models are "
                                  "models/contact)", plain(getattr(e, key)))
        elif group == "skill":
            if e.representation is None:
                raise Invalid(f"{where}.representation", "a representation", None)
            if e.reading not in self.readings:
                raise Invalid(f"{where}.reading", f"one of the readings "
                              f"{sorted(self.readings)}", e.reading)
        else:
            for key in ("representation", "reading"):
                if getattr(e, key) is not None:
                    raise Invalid(f"{where}.{key}", "null (a reference controller uses no "
                                  "model)", getattr(e, key))

    def cell(self, control_mode: ControlMode | str | None = None,
             changes: dict[str, float] | None = None) -> Cell:
        """The nominal cell of these params under ``control_mode`` (default: the headline
        mode), with ``changes`` (dotted keys of :class:`Cell`) applied."""
        mode = ControlMode(control_mode or self.eval.headline_mode)
        return self._cell_with(changes or {}, "", base=Cell(
            self.parts, self.success, self.sim, self.control, self.errors, self.sensor, mode))

    def experiment_cell(self, e: ExperimentParams,
                        control_mode: ControlMode | str | None = None) -> Cell:
        """The cell experiment ``e`` runs in: the nominal cell under ``control_mode``
        (default: the headline mode) with ``e.cell`` applied, observed as ``e.obs_mode``."""
        return dataclasses.replace(self.cell(control_mode, e.cell), obs_mode=e.obs_mode)

    def _cell_with(self, changes: dict[str, float], where: str, suffix: str = "",
                   base: Cell | None = None) -> Cell:
        cell = base or Cell(self.parts, self.success, self.sim, self.control, self.errors,
                            self.sensor)
        for key, value in changes.items():
            try:
                cell = cell.with_value(key, value)
            except Invalid as err:
                at = f"{where}.{key}{suffix}" if where else key
                raise Invalid(at, err.expected, err.found) from None
        return cell

    def method_for(self, reading: str) -> MethodParams:
        """The method switches of a named reading: ``method`` with its overrides.

        Raises
        ------
        ParamsError
            If ``readings`` has no reading of that name.
        """
        try:
            return self._method_for(reading)
        except Invalid as err:
            raise params_error("params.yaml", err) from None

    def _method_for(self, reading: str) -> MethodParams:
        if reading not in self.readings:
            raise Invalid("readings", f"a reading named {reading!r} (one of "
                          f"{sorted(self.readings)})", reading)
        try:
            return apply_overrides(self.method, self.readings[reading])
        except Invalid as err:
            raise err.under(f"readings.{reading}") from None


def _check_name(table: str, key: str) -> None:
    if NAME.match(key) is None:
        raise Invalid(f"{table}.{key}", "a key of lower-case letters, digits and '_'", key)


TABLES = ("readings", "datasets", "contact_datasets", "dagger_datasets", "experiments",
          "report")
"""The sections without defaults in code."""


def params_from_dict(data: dict[str, Any], source: str | Path = "params.yaml") -> Params:
    """Build :class:`Params` from a nested mapping; missing keys take their defaults.

    Raises
    ------
    ParamsError
        For an unknown section or key, a value of the wrong type or out of range, or a
        table entry that refers to something that does not exist.
    """
    try:
        return build(Params, data, "")
    except Invalid as err:
        raise params_error(source, err) from None


def load_params(path: str | Path) -> Params:
    """Read and validate ``params.yaml``."""
    return params_from_dict(read_yaml(path), path)


def params_to_dict(params: Params) -> dict[str, Any]:
    """Nested plain-data form of :class:`Params` (tuples as lists, enums as strings;
    readings keep only the keys they override)."""
    data = plain(params)
    data["readings"] = {name: {k: v for k, v in o.items() if v is not None}
                        for name, o in data["readings"].items()}
    return data


def section_defaults() -> dict[str, Any]:
    """The code defaults of every section that has them (the tables have none)."""
    return {f.name: plain(f.default_factory()) for f in fields(Params)  # type: ignore[misc]
            if f.name not in TABLES}


__all__ = ["TABLES", "BaseParams", "Params", "ParamsError", "load_params", "params_from_dict",
           "params_to_dict", "section_defaults"]
