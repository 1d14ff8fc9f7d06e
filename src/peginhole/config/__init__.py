"""Typed, validated parameters loaded from ``params.yaml`` (docs/parameters.md).

:mod:`~peginhole.config.loader` is the generic machinery (frozen dataclass sections
built strictly from plain data, one-line errors); :mod:`~peginhole.config.params`
holds :class:`Params` and names the module of every section. Lengths are metres,
angles radians, times seconds, rates hertz.
"""

from peginhole.config.cell import (
    Cell,
    ControlParams,
    ErrorsParams,
    PartsParams,
    SensorParams,
    SimParams,
    SuccessParams,
)
from peginhole.config.choices import (
    CaptureFormat,
    ClaimKind,
    ControllerKind,
    ControlMode,
    DtwMetric,
    Executor,
    FinalTarget,
    ForceStrategy,
    Labels,
    LongGap,
    ObsMode,
    Representation,
    RotationEncoding,
    StageTarget,
)
from peginhole.config.contact import ContactAugmentParams, ContactSkillParams
from peginhole.config.data import DemosParams, FeaturesParams, TaskSpaceParams, TransformsParams
from peginhole.config.evaluation import (
    ClaimParams,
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
from peginhole.config.loader import section_from
from peginhole.config.params import (
    BaseParams,
    Params,
    load_params,
    params_from_dict,
    params_to_dict,
    section_defaults,
)
from peginhole.config.skill import (
    AlignParams,
    AugmentParams,
    CheckParams,
    MethodOverrides,
    MethodParams,
    ModelsParams,
)

__all__ = [
    "AlignParams",
    "AugmentParams",
    "BaseParams",
    "CaptureFormat",
    "Cell",
    "CheckParams",
    "ClaimKind",
    "ClaimParams",
    "ContactAugmentParams",
    "ContactDatasetParams",
    "ContactSkillParams",
    "ControlMode",
    "ControlParams",
    "ControllerKind",
    "DaggerDatasetParams",
    "DatasetParams",
    "DemosParams",
    "DtwMetric",
    "ErrorsParams",
    "EvalParams",
    "Executor",
    "ExperimentParams",
    "ExperimentsTable",
    "FeaturesParams",
    "FinalTarget",
    "ForceStrategy",
    "Labels",
    "LongGap",
    "MethodOverrides",
    "MethodParams",
    "ModelsParams",
    "ObsMode",
    "Params",
    "PartsParams",
    "ReportParams",
    "Representation",
    "RobustnessParams",
    "RotationEncoding",
    "SensorParams",
    "SimParams",
    "StageTarget",
    "SuccessParams",
    "TaskSpaceParams",
    "TrainParams",
    "TransformsParams",
    "load_params",
    "params_from_dict",
    "params_to_dict",
    "section_defaults",
    "section_from",
]
