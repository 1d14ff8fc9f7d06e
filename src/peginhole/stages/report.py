"""Stage ``report``: ``reports/report.md`` and ``report.html``: per control mode the
success table, the paired McNemar comparisons and the paper's claims (``report.claims``);
the kinematic check and the robustness study; the figures (Figs. 5-8 and 10-12
analogues, training curves); ``reports/success_table.json`` and
``reports/comparisons.json`` in full, and ``reports/metrics.json``, the DVC metrics:
the success rate under the headline mode of the experiments ``report.metrics`` names,
numbers only, few enough for ``dvc exp show`` to fit a terminal. Every path it reads is
an argument of its command line."""

from __future__ import annotations

import json
import logging
import os
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from peginhole.artifacts import atomic_dir, atomic_file, read_table
from peginhole.config import Params
from peginhole.errors import InputError
from peginhole.reporting.evaluation_plots import plot_rollouts, plot_success, plot_training
from peginhole.reporting.html import html_report
from peginhole.reporting.report import (
    Result,
    check_section,
    comparisons,
    label,
    markdown,
    robustness_comparison_section,
    robustness_section,
)
from peginhole.seeding import rng_for

log = logging.getLogger(__name__)

FIGURES = ("success_rates.png", "rollouts.png", "rollouts_generalisation.png", "training.png",
           "rollouts_contact.png")


@dataclass(frozen=True)
class ReportInputs:
    """The folders and files the report reads (the stage's command line)."""

    evaluations: Path  # data/eval: <experiment>/<mode>/episodes.parquet, trajectories.parquet
    metrics: Path  # reports/eval: <experiment>/<mode>.json
    model_figures: Path  # reports/figures/models: <reading>/*.png
    train: Path  # reports/train: <dataset>/seed_<k>.csv
    check: Path  # reports/check: <reading>.json
    robustness: Path  # reports/robustness.json
    robustness_figure: Path  # reports/figures/robustness.png
    robustness_comparisons: Path  # reports/robustness_comparisons.json
    touch_figure: Path  # reports/figures/touch_demos.png


def _require(path: Path, what: str) -> Path:
    if not path.exists():
        raise InputError(path, "file", what, "no such file")
    return path


def load_results(params: Params, eval_dir: Path, metrics_dir: Path
                 ) -> dict[str, dict[str, Result]]:
    """``{mode: {key: Result}}`` for every experiment of the table, in table order."""
    by_mode: dict[str, dict[str, Result]] = {}
    for mode in params.eval.control_modes:
        for key in params.experiments.names():
            path = _require(metrics_dir / key / f"{mode.value}.json",
                            f"the metrics of experiment {key} under {mode.value} (run its "
                            "evaluate stage)")
            episodes = read_table(eval_dir / key / mode.value / "episodes.parquet",
                                  ("seed", "state_id", "success"))
            by_mode.setdefault(mode.value, {})[key] = Result(key, json.loads(path.read_text()),
                                                             episodes)
    return by_mode


def _curves(params: Params, train_dir: Path) -> dict[str, list[pd.DataFrame]]:
    """The training curves of every dataset (the contact path's too), one table per seed."""
    return {name: [pd.read_csv(_require(train_dir / name / f"seed_{k}.csv",
                                        f"the training curve of {name} seed {k}"))
                   for k in range(params.train.seeds)]
            for name in (*params.datasets, *params.wrench_datasets)}


def _checks(params: Params, check_dir: Path) -> dict[str, dict]:
    return {reading: json.loads(_require(check_dir / f"{reading}.json",
                                         f"the kinematic check of reading {reading}").read_text())
            for reading in params.readings}


def _figures(params: Params, by_mode: dict[str, dict[str, Result]], inputs: ReportInputs,
             labels: dict[str, str], folder: Path) -> None:
    headline = params.eval.headline_mode.value
    rng = rng_for(params.base.seed, "report")
    plot_success({m: {k: (r.metrics["success_rate"], r.metrics["interval_low"],
                          r.metrics["interval_high"]) for k, r in res.items()}
                  for m, res in by_mode.items()}, labels, folder / FIGURES[0])
    for name, keys, title in (
            (FIGURES[1], params.report.rollouts, f"successful roll-outs, {headline} (Fig. 10)"),
            (FIGURES[2], params.report.generalisation,
             f"generalisation roll-outs, {headline} (Fig. 12)"),
            (FIGURES[4], params.report.contact_rollouts,
             f"contact skill roll-outs, {headline}: lateral offset from the believed axis")):
        if not keys:
            continue
        traj = {k: pd.read_parquet(inputs.evaluations / k / headline / "trajectories.parquet")
                for k in keys}
        plot_rollouts(traj, {k: by_mode[headline][k].episodes for k in keys},
                      {k: labels[k] for k in keys}, folder / name, title, rng)
    plot_training(_curves(params, inputs.train), folder / FIGURES[3])


def run_report(params: Params, inputs: ReportInputs, out: Path) -> None:
    """Build the report into the folder ``out`` (its figures into ``out/figures/evaluation``)."""
    by_mode = load_results(params, inputs.evaluations, inputs.metrics)
    comps = {mode: comparisons(results, params.base.seed) for mode, results in by_mode.items()}
    labels = {key: label(key, r.metrics) for results in by_mode.values()
              for key, r in results.items()}
    fig_dir = out / "figures" / "evaluation"
    with atomic_dir(fig_dir) as tmp:
        _figures(params, by_mode, inputs, labels, tmp)
    figures = [os.path.relpath(fig_dir / f, out) for f in FIGURES if (fig_dir / f).exists()]
    figures += sorted(os.path.relpath(f, out) for f in inputs.model_figures.glob("*/*.png"))
    figures.append(os.path.relpath(_require(inputs.touch_figure, "the contact demonstrations' "
                                            "figure (run the touch_figures stage)"), out))
    robustness = json.loads(_require(inputs.robustness, "the robustness metrics (run the "
                                     "robustness stage)").read_text())
    paired = json.loads(_require(inputs.robustness_comparisons, "the robustness study's "
                                 "paired tests (run the robustness stage)").read_text())
    extra = check_section(_checks(params, inputs.check)) + robustness_section(
        robustness, params.eval.headline_mode.value,
        os.path.relpath(inputs.robustness_figure, out)) + robustness_comparison_section(paired)
    ranked = [k for k in params.experiments.names() if k not in params.report.unranked]
    text = markdown(by_mode, comps, ranked, params.report.claims,
                    (params.eval.headline_mode.value, params.eval.headline_reason), figures,
                    extra, params.report.notes)
    for name, content in (("report.md", text), ("report.html", html_report(text, out))):
        with atomic_file(out / name) as tmp:
            tmp.write_text(content)
    table: dict[str, dict[str, dict]] = {}
    for mode, results in by_mode.items():
        for key, r in results.items():
            table.setdefault(key, {})[mode] = {k: r.metrics[k] for k in (
                "success_rate", "interval_low", "interval_high", "n_episodes", "per_seed")}
    with atomic_file(out / "success_table.json") as tmp:
        tmp.write_text(json.dumps(table, indent=2) + "\n")
    with atomic_file(out / "comparisons.json") as tmp:
        tmp.write_text(json.dumps(comps, indent=2) + "\n")
    headline = by_mode[params.eval.headline_mode.value]
    metrics = {k: round(r.metrics["success_rate"], 4) for k, r in headline.items()
               if k in (params.report.metrics or headline)}
    with atomic_file(out / "metrics.json") as tmp:  # what dvc metrics / exp show compare
        tmp.write_text(json.dumps(metrics, indent=2) + "\n")
    log.info("report: %d experiments, %d control modes -> %s", len(labels), len(by_mode),
             out / "report.md")
