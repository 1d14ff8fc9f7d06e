"""The ``peginhole`` command line: one sub-command per pipeline stage.

``dvc.yaml`` calls these same commands with the paths it wires, so a stage run by
hand is the stage DVC runs. Errors a user can cause are printed as one line without
a traceback, and the command exits with status 2.
"""

from __future__ import annotations

import functools
import logging
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer

from peginhole.errors import PegInHoleError

app = typer.Typer(
    name="peginhole",
    help="ProMP-augmented behavioural cloning for peg-in-hole assembly (Zang et al. 2023): "
    "run single stages of the DVC pipeline by hand.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

log = logging.getLogger("peginhole")

F = TypeVar("F", bound=Callable[..., Any])

ParamsOpt = Annotated[Path, typer.Option("--params", help="Parameter file (params.yaml).")]


def _stage(func: F) -> F:
    """Run a stage with logging and timing; turn user errors into a one-line message."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        logging.basicConfig(level=logging.INFO, format="%(message)s", stream=sys.stderr)
        start = time.perf_counter()
        try:
            result = func(*args, **kwargs)
        except PegInHoleError as err:
            typer.echo(f"error: {err}", err=True)
            raise typer.Exit(code=2) from None
        log.info("%s: done in %.2f s", func.__name__, time.perf_counter() - start)
        return result

    return wrapper  # type: ignore[return-value]


@app.command()
@_stage
def demos(
    out: Annotated[Path, typer.Option(help="Folder to write the raw demonstrations into.")] = Path(
        "data/raw"),
    params: ParamsOpt = Path("params.yaml"),
) -> None:
    """Stage demos: raw marker CSVs + rigid_bodies.json (+ truth.parquet if synthetic).

    With demos.source = synthetic, a seeded synthetic human demonstrator and a
    simulated motion-capture system write demos.n_demos demonstrations; otherwise the
    recorded CSVs in the folder demos.source are validated and copied.
    """
    from peginhole.config import load_params
    from peginhole.stages.demos import run_demos

    run_demos(load_params(params), out)


@app.command()
@_stage
def transforms(
    raw: Annotated[Path, typer.Option(help="Folder of raw demonstrations (stage demos).")] = Path(
        "data/raw"),
    out: Annotated[Path, typer.Option(help="Folder for poses.parquet and report.json.")] = Path(
        "data/poses"),
    params: ParamsOpt = Path("params.yaml"),
) -> None:
    """Stage transforms: rigid-body fits, gap handling, SE(3) smoothing -> poses.parquet.

    Fits peg and hole per frame from their visible markers (Kabsch, with outlier
    rejection), interpolates gaps up to transforms.max_gap_frames, drops or splits at
    longer ones (transforms.long_gap), smooths over transforms.smoothing_window_s.
    """
    from peginhole.config import load_params
    from peginhole.stages.transforms import run_transforms

    run_transforms(load_params(params), raw, out)


@app.command()
@_stage
def features(
    poses: Annotated[Path, typer.Option(help="poses.parquet (stage transforms).")] = Path(
        "data/poses/poses.parquet"),
    out: Annotated[Path, typer.Option(help="Folder for geometric.parquet and "
                                           "cartesian.parquet.")] = Path("data/features"),
) -> None:
    """Stage features: geometric features {x, z, alpha, beta, phi, theta, s} and Cartesian ones.

    Geometric features of the hole in the peg frame (SPEC §3 reading of Eqs. 1-8), and
    the peg pose in the hole frame as position + rotation vector.
    """
    from peginhole.stages.features import run_features

    run_features(poses, out)


@app.command()
@_stage
def align(
    features: Annotated[Path, typer.Option(help="Folder of geometric.parquet and "
                                                "cartesian.parquet (stage features).")] = Path(
        "data/features"),
    out: Annotated[Path, typer.Option(help="Folder for the aligned sets, alignment.json "
                                           "and paths.parquet.")] = Path("data/aligned"),
    params: ParamsOpt = Path("params.yaml"),
) -> None:
    """Stage align: DTW alignment onto the medoid demonstration, resampled to align.n_points.

    The DTW distance (Eq. 9) uses the standardised features of each representation;
    alpha only with method.use_alpha.
    """
    from peginhole.config import load_params
    from peginhole.stages.align import run_align

    run_align(load_params(params), features, out)


@app.command()
@_stage
def models(
    aligned: Annotated[Path, typer.Option(help="Folder of the aligned sets (stage align).")] = Path(
        "data/aligned"),
    out: Annotated[Path, typer.Option(help="Folder for <representation>.npz/.json.")] = Path(
        "models"),
    params: ParamsOpt = Path("params.yaml"),
) -> None:
    """Stage models: ProMP (Eqs. 10-11) and time stages (Eq. 14) per representation.

    models.n_basis RBFs per dimension, ridge weights, weight distribution by maximum
    likelihood; stages by models.l_thre / models.t_thre, a Gaussian per stage.
    """
    from peginhole.config import load_params
    from peginhole.stages.models import run_models

    run_models(load_params(params), aligned, out)


@app.command("model-figures")
@_stage
def model_figures(
    aligned: Annotated[Path, typer.Option(help="Folder of the aligned sets.")] = Path(
        "data/aligned"),
    models_dir: Annotated[Path, typer.Option("--models", help="Folder of the models.")] = Path(
        "models"),
    out: Annotated[Path, typer.Option(help="Folder for the PNG figures.")] = Path(
        "reports/figures"),
    params: ParamsOpt = Path("params.yaml"),
) -> None:
    """Stage model_figures: aligned demonstrations, ProMP mean +- 2 sigma and samples, stages.

    Analogues of the paper's Figs. 5-8 for both representations.
    """
    from peginhole.config import load_params
    from peginhole.stages.model_figures import run_model_figures

    run_model_figures(load_params(params), aligned, models_dir, out)


@app.command()
@_stage
def check(
    features: Annotated[Path, typer.Option(help="Folder of the feature tables.")] = Path(
        "data/features"),
    out: Annotated[Path, typer.Option(help="Metrics JSON to write.")] = Path(
        "reports/kinematic_check.json"),
    reading: Annotated[str, typer.Option(help="default, literal (the paper read literally, "
                                              "SPEC 4a) or both.")] = "both",
    params: ParamsOpt = Path("params.yaml"),
) -> None:
    """Stage check: closed-loop kinematic check of the knowledge action.

    From check.n_states seeded task-space states, apply the knowledge action with
    perfect tracking and no contact for up to check.max_steps steps; count clean
    insertions and misaligned entries, per representation and reading.
    """
    from peginhole.config import load_params
    from peginhole.errors import ParamsError
    from peginhole.stages.check import READINGS, run_check

    if reading not in (*READINGS, "both"):
        raise ParamsError("--reading", "value", "default, literal or both", repr(reading))
    readings = READINGS if reading == "both" else (reading,)
    metrics = run_check(load_params(params), features, out, readings)
    for rep, by_reading in metrics.items():
        for name, m in by_reading.items():
            typer.echo(f"{rep:<10} {name:<8} clean insertions "
                       f"{100 * m['clean_insertion_rate']:5.1f}%  misaligned entries "
                       f"{100 * m['misaligned_entry_rate']:5.1f}%"
                       f"  ({m['n_states']} states, {m['n_stages']} stages)")


@app.command()
@_stage
def augment(
    models_dir: Annotated[Path, typer.Option("--models", help="Folder of the skill models.")
                          ] = Path("models"),
    poses: Annotated[Path, typer.Option(help="poses.parquet (for the naive EXP_3 set).")] = Path(
        "data/poses/poses.parquet"),
    features: Annotated[Path, typer.Option(help="Folder of the feature tables (for the "
                                                "literal-reading dataset).")] = Path(
        "data/features"),
    out: Annotated[Path, typer.Option(help="Folder for the datasets.")] = Path("data/bc"),
    params: ParamsOpt = Path("params.yaml"),
) -> None:
    """Stage augment: BC datasets EXP_1 (geometric ProMP), EXP_2 (Cartesian), EXP_3 (naive).

    Knowledge actions along closed-loop roll-outs from augment.n_starts seeded
    task-space states (plus augment.noisy_copies perturbed copies); the naive set pairs
    each demonstration state with its increment at the control rate; exp_1_literal
    uses the paper-literal reading.
    """
    from peginhole.config import load_params
    from peginhole.stages.augment import run_augment

    run_augment(load_params(params), models_dir, poses, features, out)


@app.command()
@_stage
def train(
    dataset: Annotated[Path, typer.Option(help="A BC dataset (stage augment).")] = Path(
        "data/bc/exp_1.parquet"),
    out: Annotated[Path, typer.Option(help="Folder for the policy files.")] = Path(
        "models/policies/exp_1"),
    params: ParamsOpt = Path("params.yaml"),
) -> None:
    """Stage train: the BC MLP (6 x 100, standardised, MSE, Adam, early stopping).

    Writes weights.pt, policy.pt (TorchScript), policy.json and curve.csv.
    """
    from peginhole.config import load_params
    from peginhole.stages.train import run_train

    run_train(load_params(params), dataset, out)


@app.command()
@_stage
def evaluate(
    name: Annotated[str, typer.Option(help="Experiment name (exp_1 ... gen_2).")] = "exp_1",
    controller: Annotated[str, typer.Option(help="policy (BC) or knowledge (ProMP alone).")
                          ] = "policy",
    source: Annotated[Path, typer.Option(help="Policy folder; or, for knowledge, the model "
                                              "(models/<rep>.npz) or with --reading literal "
                                              "the feature table.")] = Path(
        "models/policies/exp_1"),
    representation: Annotated[str, typer.Option(help="geometric or cartesian (knowledge "
                                                     "controllers).")] = "geometric",
    diameter: Annotated[float, typer.Option(help="Peg diameter, m.")] = 0.02,
    reading: Annotated[str, typer.Option(help="default or literal (SPEC 4a).")] = "default",
    out: Annotated[Path, typer.Option(help="Folder for episodes/trajectories.parquet.")] = Path(
        "data/eval/exp_1"),
    metrics: Annotated[Path, typer.Option(help="Metrics JSON to write.")] = Path(
        "reports/eval/exp_1.json"),
    params: ParamsOpt = Path("params.yaml"),
) -> None:
    """Stage evaluate: PyBullet roll-outs of one experiment on eval.n_episodes seeded states.

    Writes per-episode results and trajectories (Parquet) and a metrics JSON: success
    rate, 95% Wilson interval, mean steps to success, failure reasons.
    """
    from peginhole.config import load_params
    from peginhole.stages.evaluate import run_evaluate

    run_evaluate(load_params(params), name, controller, source, representation, diameter,
                 reading, out, metrics)


@app.command()
@_stage
def report(
    metrics: Annotated[Path, typer.Option(help="Folder of the metrics JSONs.")] = Path(
        "reports/eval"),
    evaluations: Annotated[Path, typer.Option(help="Folder of the evaluation results.")] = Path(
        "data/eval"),
    figures: Annotated[Path, typer.Option(help="Folder of the model figures.")] = Path(
        "reports/figures"),
    out: Annotated[Path, typer.Option(help="Report folder.")] = Path("reports"),
    params: ParamsOpt = Path("params.yaml"),
) -> None:
    """Stage report: report.md and report.html with the success table and the figures."""
    from peginhole.config import load_params
    from peginhole.stages.report import run_report

    run_report(load_params(params), metrics, evaluations, figures, out)


def main() -> None:
    """Console-script entry point."""
    app()


if __name__ == "__main__":
    main()
