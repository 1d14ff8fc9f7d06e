"""Stage ``report``: ``reports/report.md`` and ``report.html``: per control mode the
success table, the paired McNemar comparisons and the paper's claims; the figures
(Figs. 5-8 and 10-12 analogues, training curves); ``reports/success_table.json`` and
``reports/comparisons.json`` as DVC metrics."""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path

import pandas as pd

from peginhole.artifacts import atomic_dir, atomic_file, read_table
from peginhole.config import Params
from peginhole.errors import InputError
from peginhole.reporting.plots import plot_rollouts, plot_success, plot_training
from peginhole.reporting.report import (
    Result,
    comparisons,
    html_page,
    label,
    markdown,
    robustness_section,
)
from peginhole.seeding import rng_for

log = logging.getLogger(__name__)

FIGURES = ("success_rates.png", "rollouts.png", "rollouts_generalisation.png", "training.png")


def load_results(params: Params, eval_dir: Path, metrics_dir: Path
                 ) -> dict[str, dict[str, Result]]:
    """``{mode: {key: Result}}`` for every experiment of the table, in table order."""
    by_mode: dict[str, dict[str, Result]] = {}
    for _, key, e in params.experiments.items():
        for mode in e.control_modes:
            path = metrics_dir / key / f"{mode.value}.json"
            if not path.exists():
                raise InputError(path, "file", f"the metrics of experiment {key} under "
                                 f"{mode.value} (run its evaluate stage)", "no such file")
            episodes = read_table(eval_dir / key / mode.value / "episodes.parquet",
                                  ("seed", "state_id", "success"))
            by_mode.setdefault(mode.value, {})[key] = Result(key, json.loads(path.read_text()),
                                                             episodes)
    return by_mode


def _curves(train_dir: Path) -> dict[str, list[pd.DataFrame]]:
    out = {}
    folders = sorted(p for p in train_dir.iterdir() if p.is_dir()) if train_dir.is_dir() else []
    for folder in folders:
        out[folder.name] = [pd.read_csv(f) for f in sorted(folder.glob("seed_*.csv"))]
    return out


def run_report(params: Params, eval_dir: Path, metrics_dir: Path, figures_dir: Path,
               out: Path, robustness: Path | None = None,
               robustness_figure: Path | None = None) -> None:
    """Build the report into the folder ``out`` (its figures into ``out/figures/evaluation``)."""
    by_mode = load_results(params, eval_dir, metrics_dir)
    comps = {mode: comparisons(results) for mode, results in by_mode.items()}
    labels = {key: label(key, r.metrics) for results in by_mode.values()
              for key, r in results.items()}
    main_keys = [k for g, k, e in params.experiments.items()
                 if g != "reference" and not e.experiment.startswith("gen")]
    rng = rng_for(params.base.seed, "report")
    headline = next(iter(by_mode))
    fig_dir = out / "figures" / "evaluation"
    with atomic_dir(fig_dir) as tmp:
        plot_success({m: {k: (r.metrics["success_rate"], r.metrics["wilson_low"],
                              r.metrics["wilson_high"]) for k, r in res.items()}
                      for m, res in by_mode.items()}, labels, tmp / FIGURES[0])
        for name, keys, title in (
                ("rollouts.png", [k for k in main_keys if k in by_mode[headline]],
                 f"successful roll-outs at 20 mm, {headline} (Fig. 10)"),
                ("rollouts_generalisation.png",
                 [k for _, k, e in params.experiments.items()
                  if e.experiment in ("exp_1", "gen_1", "gen_2") and e.reading == "default"],
                 f"generalisation to 10 and 15 mm pegs, {headline} (Fig. 12)")):
            traj = {k: pd.read_parquet(eval_dir / k / headline / "trajectories.parquet")
                    for k in keys}
            plot_rollouts(traj, {k: by_mode[headline][k].episodes for k in keys},
                          {k: labels[k] for k in keys}, tmp / name, title, rng)
        plot_training(_curves(out / "train"), tmp / FIGURES[3])
    figures = [os.path.relpath(fig_dir / f, out) for f in FIGURES]
    figures += sorted(os.path.relpath(f, out) for f in figures_dir.glob("*/*.png"))
    extra = []
    if robustness is not None:
        if not robustness.exists():
            raise InputError(robustness, "file", "the robustness metrics (run the robustness "
                             "stage)", "no such file")
        figure = os.path.relpath(robustness_figure, out) if robustness_figure else ""
        extra = robustness_section(json.loads(robustness.read_text()),
                                   params.sim.controller.value, figure)
    text = markdown(by_mode, comps, main_keys, figures, extra)
    for name, content in (("report.md", text), ("report.html", html_page(text))):
        with atomic_file(out / name) as tmp:
            tmp.write_text(content)
    table: dict[str, dict[str, dict]] = {}
    for mode, results in by_mode.items():
        for key, r in results.items():
            table.setdefault(key, {})[mode] = {k: r.metrics[k] for k in (
                "success_rate", "wilson_low", "wilson_high", "n_episodes", "per_seed")}
    with atomic_file(out / "success_table.json") as tmp:
        tmp.write_text(json.dumps(table, indent=2) + "\n")
    with atomic_file(out / "comparisons.json") as tmp:
        tmp.write_text(json.dumps(comps, indent=2) + "\n")
    log.info("report: %d experiments, %d control modes -> %s", len(labels), len(by_mode),
             out / "report.md")
