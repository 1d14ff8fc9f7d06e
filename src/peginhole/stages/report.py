"""Stage ``report``: ``reports/report.md`` and ``report.html`` with the success table,
the comparison with the paper's ranking and the figures (Figs. 5-8, 10-12 analogues);
``reports/success_table.json`` as the DVC metric summary."""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path

import pandas as pd

from peginhole.artifacts import atomic_file, atomic_files
from peginhole.config import Params
from peginhole.reporting.report import html_page, markdown, plot_rollouts, plot_success
from peginhole.seeding import rng_for

log = logging.getLogger(__name__)

MAIN = ("exp_1", "exp_2", "exp_3", "exp_4", "exp_5", "exp_1_literal", "exp_4_literal")
GENERALISATION = ("gen_1", "gen_2")
MODEL_FIGURES = ("aligned_geometric.png", "aligned_cartesian.png", "promp_geometric.png",
                 "promp_cartesian.png")


def run_report(params: Params, metrics_dir: Path, eval_dir: Path, figures_dir: Path,
               out: Path) -> None:
    """Build the report into folder ``out`` (figures into ``out/figures/evaluation``)."""
    metrics, episodes, traj = {}, {}, {}
    for name in (*MAIN, *GENERALISATION):
        path = metrics_dir / f"{name}.json"
        if not path.exists():
            continue
        metrics[name] = json.loads(path.read_text())
        episodes[name] = pd.read_parquet(eval_dir / name / "episodes.parquet")
        traj[name] = pd.read_parquet(eval_dir / name / "trajectories.parquet")
    rng = rng_for(params.base.seed, "report")
    fig_dir = out / "figures" / "evaluation"
    with atomic_files(fig_dir) as tmp:
        plot_success(metrics, tmp / "success_rates.png")
        main = [n for n in MAIN if n in traj and not n.endswith("literal")]
        plot_rollouts({n: traj[n] for n in main}, episodes, tmp / "rollouts.png",
                      "successful roll-outs at 20 mm (Fig. 10)", rng)
        gen = [n for n in ("exp_1", *GENERALISATION) if n in traj]
        plot_rollouts({n: traj[n] for n in gen}, episodes, tmp / "rollouts_generalisation.png",
                      "generalisation to 10 and 15 mm pegs (Fig. 12)", rng)
    figures = [os.path.relpath(fig_dir / f, out) for f in
               ("success_rates.png", "rollouts.png", "rollouts_generalisation.png")]
    figures += [os.path.relpath(figures_dir / f, out) for f in MODEL_FIGURES
                if (figures_dir / f).exists()]
    for name, text in (("report.md", markdown(metrics, figures)),
                       ("report.html", html_page(metrics, figures))):
        with atomic_file(out / name) as tmp:
            tmp.write_text(text)
    table = {n: {k: m[k] for k in ("success_rate", "wilson_low", "wilson_high", "n_episodes")}
             for n, m in metrics.items()}
    with atomic_file(out / "success_table.json") as tmp:
        tmp.write_text(json.dumps(table, indent=2) + "\n")
    log.info("report: %d experiments -> %s", len(metrics), out / "report.md")
