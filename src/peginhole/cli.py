"""The ``peginhole`` command line: one sub-command per pipeline stage, and tools.

``dvc.yaml`` calls these same commands with the paths it wires (no command has a
default path: ``dvc.yaml`` is the one place the pipeline's paths are written), so a
stage run by hand is the stage DVC runs. ``--params`` names the parameter file (default
``params.yaml``), before the sub-command or after it (there it wins); it is read and
validated once, by the commands that need parameters only, so the tools
(``import-capture``, ``inspect-capture``, ``export-lerobot``, ``intervals``) run
anywhere. Errors a user can cause are printed as one line without a traceback, and
the command exits with status 2.
"""

from __future__ import annotations

import functools
import inspect
import logging
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer

from peginhole.config import CaptureFormat
from peginhole.errors import PegInHoleError

app = typer.Typer(
    name="peginhole",
    help="ProMP-augmented behavioural cloning for peg-in-hole assembly (Zang et al. 2023): "
    "run single stages of the DVC pipeline by hand, import recordings, export datasets.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

log = logging.getLogger("peginhole")

F = TypeVar("F", bound=Callable[..., Any])


class _ParamsFile:
    """The parameter file of this invocation, loaded and validated on first use."""

    def __init__(self, path: Path):
        self.path = path
        self._params = None

    def get(self):
        if self._params is None:
            from peginhole.config import load_params

            self._params = load_params(self.path)
        return self._params


_PARAMS = _ParamsFile(Path("params.yaml"))


@app.callback()
def _main(params: Annotated[Path, typer.Option(
        "--params", help="Parameter file (validated before any work).")] = Path("params.yaml"),
          ) -> None:
    _PARAMS.path = params
    _PARAMS._params = None


def params():
    """The validated :class:`~peginhole.config.Params` of this invocation."""
    return _PARAMS.get()


def _table_key(table: str, key: str, keys: list[str]) -> str:
    """``key`` if the params table ``table`` has it; else the one-line user error."""
    from peginhole.errors import ParamsError

    if key not in keys:
        what = {"readings": "a reading", "datasets": "a dataset",
                "contact_datasets": "a contact dataset", "dagger_datasets": "a DAgger dataset",
                "experiments": "an experiment"}[table]
        raise ParamsError(_PARAMS.path, table, f"{what} named {key!r} (one of {keys})")
    return key


def _reading(name: str) -> str:
    return _table_key("readings", name, list(params().readings))


_CONTACT_MODELS = Annotated[Path, typer.Option(
    "--models", help="Folder of the contact skill's models.", show_default=False)]

_PARAMS_OPTION = Annotated[Path | None, typer.Option(
    "--params", help="Parameter file, as before the sub-command (default params.yaml); read "
    "only by commands that need parameters.", show_default=False)]


def _stage(func: F) -> F:
    """Run a command with logging and timing; turn user errors into a one-line message.

    Adds the option ``--params`` to the command (after the sub-command; it replaces a
    ``--params`` given before it).
    """

    @functools.wraps(func)
    def wrapper(*args: Any, params_file: Path | None = None, **kwargs: Any) -> Any:
        from peginhole.interrupts import interruptible

        if params_file is not None:
            _PARAMS.path = params_file
            _PARAMS._params = None
        logging.basicConfig(level=logging.INFO, format="%(message)s", stream=sys.stderr)
        start = time.perf_counter()
        try:
            with interruptible():
                result = func(*args, **kwargs)
        except PegInHoleError as err:
            typer.echo(f"error: {err}", err=True)
            raise typer.Exit(code=2) from None
        except KeyboardInterrupt:
            typer.echo(f"{func.__name__}: interrupted; nothing written", err=True)
            raise typer.Exit(code=130) from None
        log.info("%s: done in %.2f s", func.__name__, time.perf_counter() - start)
        return result

    signature = inspect.signature(func, eval_str=True)
    wrapper.__signature__ = signature.replace(parameters=[  # type: ignore[attr-defined]
        *signature.parameters.values(),
        inspect.Parameter("params_file", inspect.Parameter.KEYWORD_ONLY, default=None,
                          annotation=_PARAMS_OPTION)])
    return wrapper  # type: ignore[return-value]


def _path(help_text: str) -> Any:
    """A path option without a default (``dvc.yaml`` or the user gives it)."""
    return typer.Option(help=help_text, show_default=False)


Reading = Annotated[str, typer.Argument(help="A reading of params.yaml's readings table "
                                             "(default, literal, ...).", show_default=False)]


@app.command()
@_stage
def demos(out: Annotated[Path, _path("Folder to write the raw demonstrations into.")]) -> None:
    """Stage demos: raw marker CSVs + rigid_bodies.json (+ truth.parquet if synthetic).

    With demos.source = synthetic, a seeded synthetic human demonstrator and a
    simulated motion-capture system write demos.n_demos demonstrations; otherwise the
    recordings in the folder demos.source (project CSVs, C3D, Motive or Nexus exports,
    demos.format, demos.label_map) are validated and written in the project's schema.
    """
    from peginhole.stages.demos import run_demos

    run_demos(params(), out)


@app.command("demos-touch")
@_stage
def demos_touch(
    recordings: Annotated[Path, _path("Folder to record the takes into: Nexus CSVs, F/T logs "
                                      "beside them, label_map.yaml, rigid_bodies.json.")],
    out: Annotated[Path, _path("Folder to write the raw demonstrations into (demo_*.csv, "
                               "wrench_*.csv, truth.parquet, touch_demos.json).")],
) -> None:
    """Stage demos_touch: contact demonstrations by feel, recorded as a lab records them.

    Draws takes (touch.n_demos successful ones, at most touch.max_draws) of a hand of
    human-arm stiffness finding the hole by feel in the simulated cell, records each as
    a Vicon Nexus CSV (the capture model of the demos section) and the log of an F/T
    sensor in the peg's handle (touch.sensor), then reads the folder back with the
    readers of your own recordings into the project's raw schema.
    """
    from peginhole.stages.demos_touch import run_demos_touch

    run_demos_touch(params(), recordings, out, _PARAMS.path)


@app.command()
@_stage
def transforms(
    raw: Annotated[Path, _path("Folder of raw demonstrations (stage demos).")],
    out: Annotated[Path, _path("Folder for poses.parquet and report.json.")],
) -> None:
    """Stage transforms: rigid-body fits, gap handling, SE(3) smoothing -> poses.parquet.

    Fits peg and hole per frame from their visible markers (Kabsch, with outlier
    rejection), interpolates gaps up to transforms.max_gap_frames, drops or splits at
    longer ones (transforms.long_gap), smooths over transforms.smoothing_window_s.
    """
    from peginhole.stages.transforms import run_transforms

    run_transforms(params(), raw, out)


@app.command()
@_stage
def features(
    poses: Annotated[Path, _path("poses.parquet (stage transforms).")],
    out: Annotated[Path, _path("Folder for geometric.parquet and cartesian.parquet.")],
) -> None:
    """Stage features: geometric features {x, z, alpha, beta, phi, theta, s} and Cartesian ones.

    Geometric features of the hole in the peg frame (Eqs. 1-8, docs/method.md), and
    the peg pose in the hole frame as position + rotation vector
    (features.cartesian_rotation).
    """
    from peginhole.stages.features import run_features

    run_features(params(), poses, out)


@app.command()
@_stage
def align(
    reading: Reading,
    features: Annotated[Path, _path("Folder of the feature tables (stage features).")],
    out: Annotated[Path, _path("Folder for the aligned sets, alignment.json, paths.parquet.")],
) -> None:
    """Stage align: DTW alignment onto the medoid demonstration, resampled to align.n_points.

    The DTW distance (Eq. 9) uses the standardised features of each representation;
    alpha only if the reading sets use_alpha.
    """
    from peginhole.stages.align import run_align

    run_align(params(), _reading(reading), features, out)


@app.command()
@_stage
def models(
    reading: Reading,
    aligned: Annotated[Path, _path("Folder of the reading's aligned sets (stage align).")],
    out: Annotated[Path, _path("Folder for <representation>.npz/.json.")],
) -> None:
    """Stage models: ProMP (Eqs. 10-11) and time stages (Eq. 14) per representation.

    models.n_basis RBFs per dimension, ridge weights, weight distribution by maximum
    likelihood; stages by models.l_thre / models.t_thre, a Gaussian per stage.
    """
    from peginhole.stages.models import run_models

    run_models(params(), _reading(reading), aligned, out)


@app.command("model-figures")
@_stage
def model_figures(
    reading: Reading,
    aligned: Annotated[Path, _path("Folder of the reading's aligned sets.")],
    models_dir: Annotated[Path, typer.Option("--models", help="Folder of the reading's models.",
                                             show_default=False)],
    out: Annotated[Path, _path("Folder for the PNG figures.")],
) -> None:
    """Stage model_figures: aligned demonstrations, ProMP mean +- 2 sigma and samples, stages.

    Analogues of the paper's Figs. 5-8 for both representations.
    """
    from peginhole.stages.model_figures import run_model_figures

    run_model_figures(params(), _reading(reading), aligned, models_dir, out)


@app.command()
@_stage
def check(
    reading: Reading,
    models_dir: Annotated[Path, typer.Option("--models", help="Folder of the reading's models.",
                                             show_default=False)],
    out: Annotated[Path, _path("Metrics JSON to write.")],
) -> None:
    """Stage check: closed-loop kinematic check of the knowledge action.

    From check.n_states seeded task-space states, apply the knowledge action with
    perfect tracking and no contact for up to check.max_steps steps; count clean
    insertions and misaligned entries per representation.
    """
    from peginhole.stages.check import run_check

    for rep, m in run_check(params(), _reading(reading), models_dir, out).items():
        typer.echo(f"{rep:<10} {reading:<8} clean insertions "
                   f"{100 * m['clean_insertion_rate']:5.1f}%  misaligned entries "
                   f"{100 * m['misaligned_entry_rate']:5.1f}%"
                   f"  ({m['n_states']} states, {m['n_stages']} stages)")


@app.command()
@_stage
def augment(
    dataset: Annotated[str, typer.Argument(help="A key of params.yaml's datasets table.",
                                           show_default=False)],
    models_dir: Annotated[Path, typer.Option("--models", help="Folder of the dataset "
                                             "reading's models.", show_default=False)],
    aligned: Annotated[Path, _path("Folder of the dataset reading's aligned sets.")],
    poses: Annotated[Path, _path("poses.parquet (demonstration labels).")],
    out: Annotated[Path, _path("The dataset's Parquet file.")],
) -> None:
    """Stage augment: one BC dataset (datasets.<name>): knowledge or demonstration labels.

    Knowledge labels along closed-loop roll-outs from augment.n_starts seeded
    task-space states (plus augment.noisy_copies perturbed copies); demonstration
    labels from the demonstrations with the knowledge action's target rule
    (demo_target) or their per-frame increments (demo_per_frame).
    """
    from peginhole.stages.augment import run_augment

    run_augment(params(), _table_key("datasets", dataset, list(params().datasets)), models_dir,
                aligned, poses, out)


@app.command("contact-models")
@_stage
def contact_models(
    poses: Annotated[Path, _path("poses.parquet of the contact demonstrations.")],
    features: Annotated[Path, _path("Folder of the contact demonstrations' features.")],
    out: Annotated[Path, _path("Folder for the contact skill's models.")],
) -> None:
    """Stage contact_models: the contact skill's approach ProMP and face model.

    The approach (each contact demonstration up to its first contact) gets the paper's
    ProMP and time stages; the face frames a Gaussian over the centre-of-pressure
    direction and the hole offset (docs/method.md, "The contact skill").
    """
    from peginhole.stages.contact_models import run_contact_models

    run_contact_models(params(), poses, features, out)


@app.command("augment-contact")
@_stage
def augment_contact(
    dataset: Annotated[str, typer.Argument(help="A key of params.yaml's contact_datasets "
                                           "table.", show_default=False)],
    models_dir: _CONTACT_MODELS,
    poses: Annotated[Path, _path("poses.parquet of the contact demonstrations.")],
    out: Annotated[Path, _path("The dataset's Parquet file.")],
) -> None:
    """Stage augment_contact: one BC dataset of contact_datasets, the wrench in the state.

    contact_rollout: the contact skill rolled out in the cell under sampled errors,
    every visited state labelled with its clean action (EXP_6); demo_per_frame: the
    contact demonstrations' own increments (EXP_6's naive twin).
    """
    from peginhole.stages.augment_contact import run_augment_contact

    run_augment_contact(params(), _table_key("contact_datasets", dataset,
                                             list(params().contact_datasets)),
                        models_dir, poses, out)


@app.command("relabel-contact")
@_stage
def relabel_contact(
    dataset: Annotated[str, typer.Argument(help="A key of params.yaml's dagger_datasets "
                                           "table.", show_default=False)],
    models_dir: _CONTACT_MODELS,
    policies: Annotated[Path, _path("Folder of the base dataset's policies (seed_<k>/).")],
    base: Annotated[Path, _path("The base dataset's Parquet file.")],
    out: Annotated[Path, _path("The dataset's Parquet file.")],
) -> None:
    """Stage relabel_contact: one DAgger dataset of dagger_datasets.

    The base dataset's policies drive the peg in the cell under sampled errors, the
    contact skill labels every state they visit; written with the base's rows.
    """
    from peginhole.stages.relabel_contact import run_relabel_contact

    run_relabel_contact(params(), _table_key("dagger_datasets", dataset,
                                             list(params().dagger_datasets)),
                        models_dir, policies, base, out)


@app.command()
@_stage
def train(
    data: Annotated[Path, _path("A BC dataset (stage augment).")],
    out: Annotated[Path, _path("Folder for the policies, seed_<k>/ each.")],
    metrics: Annotated[Path, _path("Training metrics JSON to write.")],
    curves: Annotated[Path, _path("Folder for the training curves, seed_<k>.csv each.")],
) -> None:
    """Stage train: train.seeds BC MLPs (6 x 100, standardised, MSE, Adam).

    Every dataset trains for train.gradient_steps; the best validation checkpoint is
    kept. Writes weights.pt, policy.json, policy.onnx and policy.pt2 per seed.
    """
    from peginhole.stages.train import run_train

    run_train(params(), data, out, metrics, curves)


@app.command()
@_stage
def evaluate(
    experiment: Annotated[str, typer.Argument(help="A key of params.yaml's experiments table.",
                                              show_default=False)],
    out: Annotated[Path, _path("Folder for <mode>/episodes.parquet and trajectories.parquet.")],
    metrics: Annotated[Path, _path("Folder for <mode>.json metrics.")],
    models_dir: Annotated[Path | None, typer.Option(
        "--models", help="Folder of the reading's models (skill experiments).",
        show_default=False)] = None,
    policies: Annotated[Path | None, _path(
        "Folder of the dataset's policies (policy experiments).")] = None,
) -> None:
    """Stage evaluate: PyBullet roll-outs of one experiment on eval.n_episodes seeded states.

    Under each of eval.control_modes, every seed of a policy experiment.
    Writes per-episode results and trajectories (Parquet) and a metrics JSON per mode:
    pooled success rate, 95% Wilson interval, per-seed rates, failure reasons, contact
    statistics.
    """
    from peginhole.stages.evaluate import run_evaluate

    keys = params().experiments.names()
    run_evaluate(params(), _table_key("experiments", experiment, keys), out, metrics, models_dir,
                 policies)


@app.command()
@_stage
def robustness(
    models_dir: Annotated[Path, typer.Option("--models", help="Folder of the models, "
                                             "<reading>/ each (skill controllers).",
                                             show_default=False)],
    policies: Annotated[Path, _path("Folder of the policies, <dataset>/ each.")],
    out: Annotated[Path, _path("Folder for episodes.parquet.")],
    metrics: Annotated[Path, _path("robustness.json to write.")],
    figure: Annotated[Path, _path("The curves' PNG to write.")],
    curves: Annotated[Path, _path("Folder for the curves' CSVs, <factor>/<controller>.csv.")],
    comparisons: Annotated[Path, _path("JSON of the paired tests of robustness.compare.")],
) -> None:
    """Stage robustness: success of robustness.controllers with each factor varied alone.

    Each factor of robustness.factors (a dotted key of the cell, or keys joined by +, and
    its levels) varied alone from the nominal cell, under eval.headline_mode, on
    robustness.n_episodes seeded states a point (the same for every controller), for
    the controllers robustness.factor_controllers names; paired tests of
    robustness.compare at every level.
    """
    from peginhole.stages.robustness import run_robustness

    run_robustness(params(), models_dir, policies, out, metrics, figure, curves, comparisons)


@app.command()
@_stage
def report(
    evaluations: Annotated[Path, _path("Folder of the evaluation results (data/eval).")],
    metrics: Annotated[Path, _path("Folder of the evaluation metrics (reports/eval).")],
    figures: Annotated[Path, _path("Folder of the model figures, <reading>/ each.")],
    train: Annotated[Path, _path("Folder of the training curves, <dataset>/ each.")],
    check: Annotated[Path, _path("Folder of the kinematic checks, <reading>.json each.")],
    robustness_metrics: Annotated[Path, typer.Option(
        "--robustness", help="robustness.json of the robustness stage.", show_default=False)],
    robustness_figure: Annotated[Path, _path("The robustness curves' PNG.")],
    robustness_comparisons: Annotated[Path, _path(
        "The robustness stage's paired tests (JSON).")],
    touch_figure: Annotated[Path, _path("The contact demonstrations' PNG (touch_figures).")],
    out: Annotated[Path, _path("Report folder.")],
) -> None:
    """Stage report: report.md and report.html: tables per control mode, paired tests, figures."""
    from peginhole.stages.report import ReportInputs, run_report

    run_report(params(), ReportInputs(evaluations, metrics, figures, train, check,
                                      robustness_metrics, robustness_figure,
                                      robustness_comparisons, touch_figure), out)


@app.command("touch-figures")
@_stage
def touch_figures(
    poses: Annotated[Path, _path("poses.parquet of the contact demonstrations, with the wrench.")],
    raw: Annotated[Path, _path("Their raw folder (stage demos_touch), for touch_demos.json.")],
    out: Annotated[Path, _path("The PNG to write.")],
) -> None:
    """Stage touch_figures: per contact demonstration the tip and the force over time, the
    phases shaded, and a top view of the touch and the search."""
    from peginhole.stages.touch_figures import run_touch_figures

    run_touch_figures(params(), poses, raw, out)


@app.command("import-capture")
@_stage
def import_capture(
    files: Annotated[list[Path], typer.Argument(help="Capture files (C3D, Motive CSV, Nexus "
                                                     "CSV, or the project's CSV).",
                                                show_default=False)],
    label_map: Annotated[Path, typer.Option("--map", help="Label map (YAML): which capture "
                                            "label is which marker (docs/capture.md).",
                                            show_default=False)],
    bodies: Annotated[Path, _path("rigid_bodies.json: the markers in each body frame.")],
    out: Annotated[Path, _path("Folder to write demo_<name>.csv (with wrench_<name>.csv "
                               "for a force/torque channel) and rigid_bodies.json into.")],
    capture_format: Annotated[CaptureFormat, typer.Option(
        "--format", help="Format of the files; auto detects it from each file's content.")
                              ] = CaptureFormat.AUTO,
) -> None:
    """Convert motion-capture exports to the project's raw CSV schema, to inspect them.

    Reads every file, picks the peg and hole markers with the label map, turns Y-up
    captures into Z-up, converts to metres and validates each demonstration as the
    pipeline would; with the map's wrench section, also each recording's force/torque
    channel (C3D analogs or an F/T log beside it) and the sensor pose. Writes nothing
    if any file fails.
    """
    from peginhole.capture.convert import import_captures

    for path in import_captures(files, label_map, bodies, out, capture_format.value):
        typer.echo(str(path))


@app.command("inspect-capture")
@_stage
def inspect_capture(
    file: Annotated[Path, typer.Argument(help="A capture file.", show_default=False)],
    capture_format: Annotated[CaptureFormat, typer.Option(
        "--format", help="Format of the file; auto detects it from its content.")
                              ] = CaptureFormat.AUTO,
) -> None:
    """Print a capture's format, rate, frames, markers and missing samples.

    For a Motive export with rigid bodies, also the difference between the project's
    rigid fit of each body's markers and Motive's own pose.
    """
    from peginhole.capture import check_rigid_fit, read_capture, rigid_body_poses

    c = read_capture(file, capture_format.value)
    typer.echo(f"{file}: {c.format}, {c.rate_hz:g} Hz, {len(c.time)} frames, "
               f"{len(c.labels)} markers, {int(c.missing.sum())} missing samples, "
               f"units {c.source_units}, {c.up_axis} up")
    for label, missing in zip(c.labels, c.missing.sum(axis=0), strict=True):
        typer.echo(f"  {label}: {int(missing)} missing")
    if c.format == "motive":
        for name in rigid_body_poses(file):
            s = check_rigid_fit(file, name).summary()
            typer.echo(f"  rigid body {name}: fit vs Motive over {s['frames']} frames: "
                       f"position RMS {s['position_rms_mm']:.3f} mm (max "
                       f"{s['position_max_mm']:.3f}), rotation RMS "
                       f"{s['rotation_rms_deg']:.3f} deg (max {s['rotation_max_deg']:.3f})")


@app.command("intervals")
@_stage
def intervals(
    episodes: Annotated[Path, typer.Argument(
        help="An evaluation's episodes.parquet (seed, state_id, success columns).",
        show_default=False)],
    seed: Annotated[int, typer.Option(help="The bootstrap's base seed (base.seed).")
                    ] = 20231109,
) -> None:
    """Print a rate's per-seed rates, its seed-aware interval and the episodes' Wilson one.

    The seed-aware interval is the report's (docs/evaluation.md): a two-level bootstrap
    over the training seeds and the states; the Wilson interval counts every episode as
    independent.
    """
    from peginhole.artifacts import read_table
    from peginhole.evaluation.summary import summarise

    table = read_table(episodes, ("seed", "state_id", "success", "failure_reason"))
    key = f"{episodes.parent.parent.name}/{episodes.parent.name}"  # <experiment>/<mode>
    s = summarise(table, True, seed, key)  # the report's bootstrap streams
    per_seed = " / ".join(f"{100 * r:.1f}" for r in s["per_seed"])
    typer.echo(f"{episodes}: {100 * s['success_rate']:.1f}% of {s['n_episodes']} episodes, "
               f"{s['n_seeds']} seeds ({per_seed}%)")
    typer.echo(f"  seed-aware 95% interval [{100 * s['interval_low']:.1f}, "
               f"{100 * s['interval_high']:.1f}]%; Wilson (episodes independent) "
               f"[{100 * s['wilson_low']:.1f}, {100 * s['wilson_high']:.1f}]%")


@app.command("export-lerobot")
@_stage
def export_lerobot(
    dataset: Annotated[Path, typer.Argument(help="A BC dataset (stage augment).",
                                            show_default=False)],
    out: Annotated[Path, _path("Folder for the LeRobot v3.0 dataset.")],
    fps: Annotated[int | None, typer.Option(
        help="Frames per second (an integer); default: the dataset's own, from its Parquet "
        "metadata (peginhole.fps, written by augment). Needed only for a file without it.",
        show_default=False)] = None,
    task: Annotated[str | None, typer.Option(
        help="The task's text; default: 'insert the peg into the hole (<the dataset's "
        "description>)'.", show_default=False)] = None,
    robot_type: Annotated[str, typer.Option(help="info.json's robot_type.")] = "franka_panda",
    copies: Annotated[bool, typer.Option(
        "--copies/--no-copies", help="Also export the perturbed copies (copy >= 1), as "
        "episodes of their own flagged 'perturbed'.")] = False,
    val_fraction: Annotated[float, typer.Option(
        help="Fraction of the sources (start_id: roll-outs or demonstrations) in the val "
        "split.")] = 0.1,
    split_seed: Annotated[int, typer.Option(help="Seed of the train/val split.")] = 0,
) -> None:
    """Write a BC dataset as a LeRobot v3.0 dataset (Parquet and meta/), with pyarrow alone.

    At the dataset's own frame rate; observation.state is the tip position and the first
    two columns of the rotation matrix; train/val split by source (docs/capture.md).
    """
    from peginhole.export.lerobot import export_lerobot as export

    info = export(dataset, out, fps, task, robot_type=robot_type, include_copies=copies,
                  val_fraction=val_fraction, split_seed=split_seed)
    splits = ", ".join(f"{k} {v}" for k, v in info["splits"].items())
    typer.echo(f"{dataset} -> {out}: {info['total_episodes']} episodes ({splits}), "
               f"{info['total_frames']} frames at {info['fps']} Hz")


def main() -> None:
    """Console-script entry point."""
    app()


if __name__ == "__main__":
    main()
