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


def main() -> None:
    """Console-script entry point."""
    app()


if __name__ == "__main__":
    main()
