"""Typed, validated parameters loaded from ``params.yaml``.

Each section of ``params.yaml`` maps to a frozen dataclass that checks its values
in ``__post_init__``; :func:`load_params` turns any violation into a
:class:`~peginhole.errors.ParamsError` naming the file, the key, what was expected
and what was found, before any stage does work. Lengths are metres, angles
radians, times seconds, rates hertz.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, get_type_hints

import yaml

from peginhole.errors import ParamsError


class _Invalid(Exception):
    def __init__(self, key: str, expected: str, found: Any):
        self.key, self.expected, self.found = key, expected, found
        super().__init__(f"{key}: expected {expected}, found {found!r}")


def _check(obj: Any, key: str, ok: Callable[[Any], bool], expected: str) -> None:
    value = getattr(obj, key)
    if not ok(value):
        raise _Invalid(key, expected, value)


def _positive(v: float) -> bool:
    return v > 0 and math.isfinite(v)


def _non_negative(v: float) -> bool:
    return v >= 0 and math.isfinite(v)


@dataclass(frozen=True)
class BaseParams:
    """Project-wide settings: ``seed`` is the one root of every random generator."""

    seed: int = 20231109

    def __post_init__(self) -> None:
        _check(self, "seed", lambda v: v >= 0, "an integer >= 0")


@dataclass(frozen=True)
class PartsParams:
    """Peg and hole geometry, m. ``clearance_m`` is diametral (hole minus peg diameter)."""

    peg_diameter_m: float = 0.020
    clearance_m: float = 0.0004
    depth_m: float = 0.012
    peg_length_m: float = 0.060

    def __post_init__(self) -> None:
        _check(self, "peg_diameter_m", lambda v: 0.001 <= v <= 0.2, "a diameter in [0.001, 0.2] m")
        _check(self, "clearance_m", lambda v: 0 < v < self.peg_diameter_m,
               "a diametral clearance in (0, peg_diameter_m) m")
        _check(self, "depth_m", lambda v: 0.001 <= v <= 0.2, "a mating depth in [0.001, 0.2] m")
        _check(self, "peg_length_m", lambda v: v > self.depth_m, "a length > depth_m")

    @property
    def peg_radius_m(self) -> float:
        return 0.5 * self.peg_diameter_m

    @property
    def hole_radius_m(self) -> float:
        return 0.5 * (self.peg_diameter_m + self.clearance_m)


@dataclass(frozen=True)
class TaskSpaceParams:
    """Initial states (SPEC §5): tip offset, tip height above the mouth, tilt, any spin.

    The offset magnitude, the height and the tilt magnitude are uniform in their
    ranges; the offset azimuth, the tilt-axis azimuth and the spin are uniform on the
    circle.
    """

    offset_min_m: float = 0.0
    offset_max_m: float = 0.015
    height_min_m: float = 0.005
    height_max_m: float = 0.030
    tilt_max_rad: float = 0.13962634015954636  # 8 degrees

    def __post_init__(self) -> None:
        _check(self, "offset_min_m", _non_negative, "a length >= 0 m")
        _check(self, "offset_max_m", lambda v: v >= self.offset_min_m and v < 0.5,
               "a length in [offset_min_m, 0.5) m")
        _check(self, "height_min_m", _positive, "a height > 0 m")
        _check(self, "height_max_m", lambda v: self.height_min_m <= v < 1.0,
               "a height in [height_min_m, 1) m")
        _check(self, "tilt_max_rad", lambda v: 0 <= v <= math.radians(30),
               "an angle in [0, 0.5236] rad (30 degrees)")


@dataclass(frozen=True)
class DemosParams:
    """The synthetic human demonstrator and the simulated motion capture.

    ``source`` is ``"synthetic"`` or the path of a folder of recorded CSVs in the raw
    schema (README) with its ``rigid_bodies.json``.
    """

    source: str = "synthetic"
    n_demos: int = 10
    rate_hz: float = 120.0
    duration_min_s: float = 4.0
    duration_max_s: float = 8.0
    hover_min_m: float = 0.002
    hover_max_m: float = 0.005
    hesitations_max: int = 2
    hesitation_min_s: float = 0.2
    hesitation_max_s: float = 0.8
    speed_variation: float = 0.5
    tremor_pos_m: float = 0.0001
    tremor_rot_rad: float = 0.0017453292519943296  # 0.1 degree
    tremor_band_hz: tuple[float, float] = (1.0, 12.0)
    marker_noise_m: float = 0.0003
    occlusions_per_s: float = 0.3
    occlusion_max_frames: int = 6
    outlier_prob: float = 0.002
    outlier_min_m: float = 0.005
    outlier_max_m: float = 0.02
    peg_marker_side_m: float = 0.06
    peg_marker_offset_m: float = 0.07
    hole_marker_side_m: float = 0.08
    hole_marker_height_m: float = 0.005

    def __post_init__(self) -> None:
        _check(self, "source", lambda v: isinstance(v, str) and v != "",
               "'synthetic' or a folder of recorded CSVs")
        _check(self, "n_demos", lambda v: isinstance(v, int) and 2 <= v <= 10000,
               "an integer in [2, 10000] (a ProMP needs at least 2 demonstrations)")
        _check(self, "rate_hz", lambda v: 10 <= v <= 2000, "a capture rate in [10, 2000] Hz")
        _check(self, "duration_min_s", lambda v: v >= 1.0, "a duration >= 1 s")
        _check(self, "duration_max_s", lambda v: v >= self.duration_min_s,
               "a duration >= duration_min_s")
        _check(self, "hover_min_m", _positive, "a height > 0 m")
        _check(self, "hover_max_m", lambda v: v >= self.hover_min_m, "a height >= hover_min_m")
        _check(self, "hesitations_max", lambda v: isinstance(v, int) and v >= 0,
               "an integer >= 0")
        _check(self, "hesitation_min_s", _non_negative, "a duration >= 0 s")
        _check(self, "hesitation_max_s", lambda v: v >= self.hesitation_min_s,
               "a duration >= hesitation_min_s")
        _check(self, "speed_variation", lambda v: 0 <= v <= 2, "a log-speed std in [0, 2]")
        _check(self, "tremor_pos_m", lambda v: 0 <= v <= 0.005, "an amplitude in [0, 0.005] m")
        _check(self, "tremor_rot_rad", lambda v: 0 <= v <= 0.05, "an amplitude in [0, 0.05] rad")
        _check(self, "tremor_band_hz",
               lambda v: len(v) == 2 and 0 < v[0] < v[1] < 0.5 * self.rate_hz,
               "a band [low, high] with 0 < low < high < rate_hz / 2")
        _check(self, "marker_noise_m", lambda v: 0 <= v <= 0.005, "a noise std in [0, 0.005] m")
        _check(self, "occlusions_per_s", _non_negative, "a rate >= 0 per marker and second")
        _check(self, "occlusion_max_frames", lambda v: isinstance(v, int) and v >= 1,
               "an integer >= 1")
        _check(self, "outlier_prob", lambda v: 0 <= v <= 0.2, "a probability in [0, 0.2]")
        _check(self, "outlier_min_m", _non_negative, "a length >= 0 m")
        _check(self, "outlier_max_m", lambda v: v >= self.outlier_min_m,
               "a length >= outlier_min_m")
        for key in ("peg_marker_side_m", "peg_marker_offset_m", "hole_marker_side_m"):
            _check(self, key, lambda v: 0.005 <= v <= 1.0, "a length in [0.005, 1] m")
        _check(self, "hole_marker_height_m", _non_negative, "a length >= 0 m")

    @property
    def synthetic(self) -> bool:
        return self.source == "synthetic"


@dataclass(frozen=True)
class TransformsParams:
    """Rigid-body fit, gap handling and SE(3) smoothing (SPEC §4)."""

    outlier_threshold_m: float = 0.002
    jump_threshold_m: float = 0.003
    jump_half_window: int = 3
    max_gap_frames: int = 12
    long_gap: str = "drop"
    min_segment_frames: int = 120
    smoothing_window_s: float = 0.25
    min_rank_ratio: float = 0.05

    def __post_init__(self) -> None:
        _check(self, "outlier_threshold_m", lambda v: 0 < v <= 0.1, "a distance in (0, 0.1] m")
        _check(self, "jump_threshold_m", lambda v: 0 < v <= 0.1, "a distance in (0, 0.1] m")
        _check(self, "jump_half_window", lambda v: isinstance(v, int) and v >= 1,
               "an integer >= 1 (frames)")
        _check(self, "max_gap_frames", lambda v: isinstance(v, int) and v >= 0, "an integer >= 0")
        _check(self, "long_gap", lambda v: v in ("drop", "split"), "'drop' or 'split'")
        _check(self, "min_segment_frames", lambda v: isinstance(v, int) and v >= 2,
               "an integer >= 2")
        _check(self, "smoothing_window_s", lambda v: 0 <= v <= 5, "a window in [0, 5] s")
        _check(self, "min_rank_ratio", lambda v: 0 < v < 1, "a ratio in (0, 1)")


@dataclass(frozen=True)
class MethodParams:
    """The readings of SPEC §4a: each deviation from the literal paper is a switch.

    The defaults are the project's reading; :meth:`literal` returns the paper read
    literally (α everywhere, conditioned end point as the last target, no gain
    clipping, no covariance floor, no stall rule, no history constraint).
    """

    use_alpha: bool = False
    final_target: str = "nominal"
    clip_gain: bool = True
    clip_magnitudes: bool = True
    stage_cov_floor: float = 0.1
    target: str = "midpoint"
    stall_eps: float = 0.05
    max_back: int = 1

    def __post_init__(self) -> None:
        _check(self, "final_target", lambda v: v in ("nominal", "conditioned"),
               "'nominal' or 'conditioned'")
        _check(self, "stage_cov_floor", lambda v: 0 <= v <= 10,
               "a standard deviation in [0, 10] (standardised units)")
        _check(self, "target", lambda v: v in ("midpoint", "start"), "'midpoint' or 'start'")
        _check(self, "stall_eps", lambda v: 0 <= v < 1, "a fraction of a step in [0, 1)")
        _check(self, "max_back", lambda v: isinstance(v, int) and v >= -1,
               "an integer >= 0, or -1 for no history constraint")

    def literal(self) -> MethodParams:
        """The paper read literally (SPEC §4a)."""
        return dataclasses.replace(self, use_alpha=True, final_target="conditioned",
                                   clip_gain=False, clip_magnitudes=False,
                                   stage_cov_floor=0.0, stall_eps=0.0, max_back=-1)


@dataclass(frozen=True)
class AlignParams:
    """DTW alignment (Eq. 9): resampled length and local cost."""

    n_points: int = 200
    metric: str = "euclidean"

    def __post_init__(self) -> None:
        _check(self, "n_points", lambda v: isinstance(v, int) and 10 <= v <= 10000,
               "an integer in [10, 10000]")
        _check(self, "metric", lambda v: v in ("euclidean", "sqeuclidean"),
               "'euclidean' or 'sqeuclidean'")


@dataclass(frozen=True)
class ModelsParams:
    """ProMP (Eqs. 10-11) and time stages (Eq. 14), in standardised feature units."""

    n_basis: int = 20
    basis_overlap: float = 0.7
    ridge: float = 1e-6
    weight_regulariser: float = 1e-8
    joint: bool = False
    l_thre: float = 0.6
    t_thre: float = 0.1
    obs_var: float = 1e-4

    def __post_init__(self) -> None:
        _check(self, "n_basis", lambda v: isinstance(v, int) and 2 <= v <= 200,
               "an integer in [2, 200]")
        _check(self, "basis_overlap", lambda v: 0 < v < 1, "an overlap in (0, 1)")
        _check(self, "ridge", _non_negative, "a ridge factor >= 0")
        _check(self, "weight_regulariser", _non_negative, "a variance >= 0")
        _check(self, "l_thre", _positive, "a positive distance (standardised units)")
        _check(self, "t_thre", lambda v: 0 < v <= 1, "a phase span in (0, 1]")
        _check(self, "obs_var", _positive, "a positive variance (standardised units)")


@dataclass(frozen=True)
class ControlParams:
    """Clipping of every controller's increment (SPEC §2), per control step."""

    max_step_m: float = 0.001
    max_step_rad: float = 0.008726646259971648  # 0.5 degree

    def __post_init__(self) -> None:
        _check(self, "max_step_m", lambda v: 0 < v <= 0.05, "a step in (0, 0.05] m")
        _check(self, "max_step_rad", lambda v: 0 < v <= 0.5, "a step in (0, 0.5] rad")


@dataclass(frozen=True)
class CheckParams:
    """Closed-loop kinematic check of the knowledge action (perfect tracking, no contact)."""

    n_states: int = 300
    max_steps: int = 150
    insert_x_m: float = 0.0002
    insert_beta_rad: float = 0.005235987755982988  # 0.3 degree
    depth_tolerance_m: float = 0.0005
    entry_x_m: float = 0.0002
    entry_beta_rad: float = 0.017453292519943295  # 1 degree

    def __post_init__(self) -> None:
        _check(self, "n_states", lambda v: isinstance(v, int) and v >= 1, "an integer >= 1")
        _check(self, "max_steps", lambda v: isinstance(v, int) and v >= 1, "an integer >= 1")
        for key in ("insert_x_m", "insert_beta_rad", "depth_tolerance_m", "entry_x_m",
                    "entry_beta_rad"):
            _check(self, key, _positive, "a positive tolerance")


@dataclass(frozen=True)
class SuccessParams:
    """What counts as a successful insertion (docs/simulation.md, "Honest success").

    The tip within ``depth_tolerance_m`` of the full mating depth, laterally within the
    radial clearance plus ``lateral_margin_m`` of the hole axis (inside the bore, not
    beside the block), no peg-hole contact penetration above ``max_penetration_m`` at
    any time of the episode, and no force-limit stop.
    """

    depth_tolerance_m: float = 0.0005
    lateral_margin_m: float = 5e-5
    max_penetration_m: float = 1e-4

    def __post_init__(self) -> None:
        for key in ("depth_tolerance_m", "lateral_margin_m", "max_penetration_m"):
            _check(self, key, lambda v: 0 <= v < 0.01 and math.isfinite(v),
                   "a tolerance in [0, 0.01) m")


@dataclass(frozen=True)
class SimParams:
    """PyBullet settings of the environment, chosen to pass the physics validation suite.

    ``controller`` is ``"impedance"`` (a Cartesian impedance law at the tool centre,
    evaluated at every physics step) or ``"position"`` (IK and joint position control,
    the 0.1 behaviour). Time step and solver iterations bound the wall penetration;
    ``friction`` decides whether a zero-clearance peg can enter and whether a tilted
    peg wedges. The impedance gains, the force limit and the measurements behind every
    value are in docs/simulation.md.
    """

    controller: str = "impedance"
    obs_mode: str = "pose"
    time_step_s: float = 0.001
    substeps: int = 17
    free_space_substeps: int = 8
    free_space_clearance_m: float = 0.003
    solver_iterations: int = 100
    contact_erp: float = 0.8
    contact_breaking_threshold_m: float = 0.002
    contact_slop_m: float = 1e-6
    collision_margin_m: float = 5e-5
    hole_segments: int = 32
    friction: float = 0.9
    ramp_fraction: float = 0.75
    position_gain: float = 0.3
    torque_scale: float = 1.0
    stiffness_pos_n_per_m: float = 4000.0
    stiffness_rot_nm_per_rad: float = 120.0
    damping_ratio: float = 0.7
    inertia_pos_kg: float = 5.0
    inertia_rot_kgm2: float = 0.15
    null_stiffness_nm_per_rad: float = 10.0
    null_damping_nms_per_rad: float = 6.3
    force_limit_n: float = 50.0
    ik_iterations: int = 100
    ik_residual: float = 1e-6
    grasp_offset_m: float = 0.04
    max_steps: int = 200
    ik_error_m: float = 0.003
    workspace_lateral_m: float = 0.06
    workspace_height_m: float = 0.1
    workspace_below_bottom_m: float = 0.005
    fault_penetration_m: float = 0.0005
    jam_steps: int = 15

    def __post_init__(self) -> None:
        _check(self, "controller", lambda v: v in ("impedance", "position"),
               "'impedance' or 'position'")
        _check(self, "obs_mode", lambda v: v in ("pose", "pose_wrench"),
               "'pose' or 'pose_wrench'")
        _check(self, "time_step_s", lambda v: 1e-5 <= v <= 0.01, "a time step in [1e-5, 0.01] s")
        for key in ("substeps", "free_space_substeps", "solver_iterations", "ik_iterations",
                    "max_steps", "jam_steps"):
            _check(self, key, lambda v: isinstance(v, int) and v >= 1, "an integer >= 1")
        _check(self, "hole_segments", lambda v: isinstance(v, int) and 8 <= v <= 64,
               "an integer in [8, 64] (more than 16 shapes need the box-ring URDF)")
        _check(self, "contact_erp", lambda v: 0 < v <= 1, "an ERP in (0, 1]")
        _check(self, "friction", _non_negative, "a friction coefficient >= 0")
        _check(self, "contact_slop_m", lambda v: 0 <= v <= 1e-3, "a length in [0, 0.001] m")
        _check(self, "ramp_fraction", lambda v: 0 < v <= 1, "a share of the control step in (0, 1]")
        _check(self, "position_gain", lambda v: 0 < v <= 1, "a gain in (0, 1]")
        _check(self, "damping_ratio", lambda v: 0 < v <= 10, "a damping ratio in (0, 10]")
        for key in ("null_stiffness_nm_per_rad", "null_damping_nms_per_rad"):
            _check(self, key, _non_negative, "a gain >= 0")
        _check(self, "free_space_substeps", lambda v: v <= self.substeps,
               "an integer <= substeps")
        for key in ("contact_breaking_threshold_m", "collision_margin_m", "torque_scale",
                    "stiffness_pos_n_per_m", "stiffness_rot_nm_per_rad", "inertia_pos_kg",
                    "inertia_rot_kgm2", "force_limit_n", "free_space_clearance_m",
                    "ik_residual", "grasp_offset_m",
                    "ik_error_m", "workspace_lateral_m", "workspace_height_m",
                    "workspace_below_bottom_m", "fault_penetration_m"):
            _check(self, key, _positive, "a positive value")


@dataclass(frozen=True)
class AugmentParams:
    """Knowledge datasets: closed-loop roll-outs of the knowledge action (SPEC §4)."""

    n_starts: int = 400
    max_steps: int = 150
    noisy_copies: int = 1
    noise_pos_m: float = 0.0005
    noise_rot_rad: float = 0.005

    def __post_init__(self) -> None:
        _check(self, "n_starts", lambda v: isinstance(v, int) and v >= 1, "an integer >= 1")
        _check(self, "max_steps", lambda v: isinstance(v, int) and v >= 1, "an integer >= 1")
        _check(self, "noisy_copies", lambda v: isinstance(v, int) and v >= 0, "an integer >= 0")
        _check(self, "noise_pos_m", _non_negative, "a standard deviation >= 0 m")
        _check(self, "noise_rot_rad", _non_negative, "a standard deviation >= 0 rad")


@dataclass(frozen=True)
class TrainParams:
    """The BC MLP and its training (SPEC §4: 6 layers of 100 units)."""

    hidden_layers: int = 6
    hidden_units: int = 100
    learning_rate: float = 1e-3
    batch_size: int = 512
    max_epochs: int = 100
    patience: int = 15
    val_fraction: float = 0.1
    threads: int = 2

    def __post_init__(self) -> None:
        for key in ("hidden_layers", "hidden_units", "batch_size", "max_epochs", "patience",
                    "threads"):
            _check(self, key, lambda v: isinstance(v, int) and v >= 1, "an integer >= 1")
        _check(self, "learning_rate", lambda v: 0 < v < 1, "a learning rate in (0, 1)")
        _check(self, "val_fraction", lambda v: 0 < v < 0.5, "a fraction in (0, 0.5)")


@dataclass(frozen=True)
class EvalParams:
    """Evaluation in PyBullet: episodes per experiment and worker processes (0: all cores)."""

    n_episodes: int = 500
    workers: int = 0

    def __post_init__(self) -> None:
        _check(self, "n_episodes", lambda v: isinstance(v, int) and v >= 1, "an integer >= 1")
        _check(self, "workers", lambda v: isinstance(v, int) and v >= 0,
               "an integer >= 0 (0: all cores)")


@dataclass(frozen=True)
class Params:
    """All sections of ``params.yaml``."""

    base: BaseParams = field(default_factory=BaseParams)
    parts: PartsParams = field(default_factory=PartsParams)
    task_space: TaskSpaceParams = field(default_factory=TaskSpaceParams)
    demos: DemosParams = field(default_factory=DemosParams)
    transforms: TransformsParams = field(default_factory=TransformsParams)
    method: MethodParams = field(default_factory=MethodParams)
    align: AlignParams = field(default_factory=AlignParams)
    models: ModelsParams = field(default_factory=ModelsParams)
    control: ControlParams = field(default_factory=ControlParams)
    check: CheckParams = field(default_factory=CheckParams)
    sim: SimParams = field(default_factory=SimParams)
    augment: AugmentParams = field(default_factory=AugmentParams)
    train: TrainParams = field(default_factory=TrainParams)
    eval: EvalParams = field(default_factory=EvalParams)


def _coerce(section: str, key: str, value: Any, hint: Any, source: Path) -> Any:
    """Check the YAML value's type against the dataclass field's annotation."""
    where = f"{section}.{key}"
    if hint is bool:
        if not isinstance(value, bool):
            raise ParamsError(source, where, "true or false", repr(value))
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ParamsError(source, where, "an integer", repr(value))
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ParamsError(source, where, "a number", repr(value))
        return float(value)
    if hint is str:
        if not isinstance(value, str):
            raise ParamsError(source, where, "a string", repr(value))
        return value
    if getattr(hint, "__origin__", None) is tuple:
        if not isinstance(value, list | tuple) or not all(
            isinstance(v, int | float) and not isinstance(v, bool) for v in value
        ):
            raise ParamsError(source, where, "a list of numbers", repr(value))
        return tuple(float(v) for v in value)
    return value


def params_from_dict(data: dict[str, Any], source: str | Path = "params.yaml") -> Params:
    """Build :class:`Params` from a nested mapping; missing keys take their defaults.

    Raises
    ------
    ParamsError
        For an unknown section or key, a value of the wrong type or out of range.
    """
    source = Path(source)
    if not isinstance(data, dict):
        raise ParamsError(source, "top level", "a mapping of sections", type(data).__name__)
    sections = {f.name: f for f in fields(Params)}
    built = {}
    for name in data:
        if name not in sections:
            raise ParamsError(source, name, f"one of the sections {sorted(sections)}", repr(name))
    for name, f in sections.items():
        cls = f.default_factory  # type: ignore[misc]
        section_data = data.get(name) or {}
        if not isinstance(section_data, dict):
            raise ParamsError(source, name, "a mapping of keys", repr(section_data))
        hints = get_type_hints(cls)
        known = {g.name for g in fields(cls)}
        for key in section_data:
            if key not in known:
                raise ParamsError(source, f"{name}.{key}", f"one of {sorted(known)}", repr(key))
        values = {k: _coerce(name, k, v, hints[k], source) for k, v in section_data.items()}
        try:
            built[name] = cls(**values)
        except _Invalid as err:
            raise ParamsError(source, f"{name}.{err.key}", err.expected, repr(err.found)) from None
    return Params(**built)


def load_params(path: str | Path) -> Params:
    """Read and validate ``params.yaml``."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise ParamsError(path, "file", "a readable params file", str(err)) from None
    try:
        data = yaml.safe_load(text) or {}
    except yaml.YAMLError as err:
        raise ParamsError(path, "syntax", "valid YAML", str(err).splitlines()[0]) from None
    return params_from_dict(data, path)


def params_to_dict(params: Params) -> dict[str, Any]:
    """Nested plain-data form of :class:`Params` (tuples as lists), e.g. for YAML."""

    def plain(v: Any) -> Any:
        return list(v) if isinstance(v, tuple) else v

    return {
        name: {k: plain(v) for k, v in dataclasses.asdict(getattr(params, name)).items()}
        for name in (f.name for f in fields(Params))
    }
