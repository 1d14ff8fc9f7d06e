"""The evaluation report: success table, the paper's ranking, roll-out figures.

Pure functions from the per-experiment metrics and trajectories to figures, Markdown
and HTML.
"""

from __future__ import annotations

import html
import itertools
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

DESCRIPTIONS = {
    "exp_1": "geometric ProMP + BC",
    "exp_2": "Cartesian ProMP + BC",
    "exp_3": "naive BC (demonstrations only)",
    "exp_4": "geometric ProMP alone",
    "exp_5": "Cartesian ProMP alone",
    "gen_1": "EXP_1 policy, 10 mm peg",
    "gen_2": "EXP_1 policy, 15 mm peg",
    "exp_1_literal": "EXP_1, paper read literally",
    "exp_4_literal": "EXP_4, paper read literally",
}
PAPER_ORDER = ("exp_1", "exp_3", "exp_2", "exp_4", "exp_5")
"""The paper's qualitative ranking: EXP_1 best, naive BC close behind, the rest lower."""


def _pct(v: float) -> str:
    return f"{100 * v:.1f}%"


def table_rows(metrics: dict[str, dict[str, Any]]) -> list[list[str]]:
    rows = []
    for name, m in metrics.items():
        failures = ", ".join(f"{k} {v}" for k, v in m["failure_reasons"].items()) or "-"
        steps = m["mean_steps_to_success"]
        rows.append([name.upper(), DESCRIPTIONS.get(name, ""),
                     f"{1e3 * m['peg_diameter_m']:.0f} mm", _pct(m["success_rate"]),
                     f"[{_pct(m['wilson_low'])}, {_pct(m['wilson_high'])}]",
                     "-" if steps is None else f"{steps:.1f}", failures])
    return rows


HEADER = ["experiment", "controller", "peg", "success", "95% Wilson", "mean steps",
          "failures"]


def ranking_text(metrics: dict[str, dict[str, Any]]) -> str:
    """Compare the observed ranking of EXP_1..EXP_5 with the paper's."""
    present = [e for e in PAPER_ORDER if e in metrics]
    observed = sorted(present, key=lambda e: -metrics[e]["success_rate"])
    lines = [f"Observed ranking: {' > '.join(e.upper() for e in observed)}; the paper's: "
             f"{' > '.join(e.upper() for e in present)} (EXP_1 best, naive BC close behind, "
             "Cartesian ProMP + BC and both ProMP-only controllers lower)."]
    if "exp_1" in metrics and observed and observed[0] == "exp_1":
        lines.append("EXP_1 is best, as in the paper.")
    elif "exp_1" in metrics:
        lines.append(f"EXP_1 is not best: {observed[0].upper()} leads.")
    overlap = []
    for a, b in itertools.pairwise(observed):
        if metrics[a]["wilson_low"] <= metrics[b]["wilson_high"]:
            overlap.append(f"{a.upper()}/{b.upper()}")
    if overlap:
        lines.append("Neighbours whose 95% intervals overlap (not separated at this sample "
                     f"size): {', '.join(overlap)}.")
    return " ".join(lines)


def markdown(metrics: dict[str, dict[str, Any]], figures: list[str]) -> str:
    rows = table_rows(metrics)
    out = ["# Peg-in-hole: evaluation report", "",
           "Success rates in PyBullet on the same seeded initial states for every experiment "
           "(SPEC §5), with 95% Wilson intervals.", "",
           "| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    out += ["", ranking_text(metrics), ""]
    for f in figures:
        out += [f"![{Path(f).stem}]({f})", ""]
    return "\n".join(out)


def html_page(metrics: dict[str, dict[str, Any]], figures: list[str]) -> str:
    rows = table_rows(metrics)
    head = "".join(f"<th>{html.escape(h)}</th>" for h in HEADER)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>"
                   for r in rows)
    imgs = "".join(f'<p><img src="{html.escape(f)}" style="max-width:100%"></p>'
                   for f in figures)
    return ("<!doctype html><html><head><meta charset='utf-8'><title>Peg-in-hole report"
            "</title><style>table{border-collapse:collapse}td,th{border:1px solid #999;"
            "padding:3px 8px}</style></head><body><h1>Peg-in-hole: evaluation report</h1>"
            f"<table><tr>{head}</tr>{body}</table><p>{html.escape(ranking_text(metrics))}</p>"
            f"{imgs}</body></html>\n")


def plot_success(metrics: dict[str, dict[str, Any]], path: Path) -> None:
    """Success rates with 95% Wilson intervals (the paper's Fig. 11)."""
    names = list(metrics)
    rate = np.array([metrics[n]["success_rate"] for n in names])
    low = np.maximum(rate - np.array([metrics[n]["wilson_low"] for n in names]), 0.0)
    high = np.maximum(np.array([metrics[n]["wilson_high"] for n in names]) - rate, 0.0)
    fig, ax = plt.subplots(figsize=(1.1 * len(names) + 2, 3.5), constrained_layout=True)
    ax.bar(range(len(names)), 100 * rate, yerr=100 * np.vstack([low, high]), capsize=4,
           color=["C0" if not n.endswith("literal") else "C3" for n in names])
    ax.set_xticks(range(len(names)), [n.upper() for n in names], rotation=30, ha="right")
    ax.set_ylabel("success [%]")
    ax.set_ylim(0, 105)
    ax.set_title("success rate, 95% Wilson intervals")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_rollouts(trajectories: dict[str, pd.DataFrame], episodes: dict[str, pd.DataFrame],
                  path: Path, title: str, rng: np.random.Generator, n_max: int = 200) -> None:
    """Successful roll-outs: tip height over lateral offset (the paper's Figs. 10, 12)."""
    names = list(trajectories)
    fig, axes = plt.subplots(1, len(names), figsize=(3.2 * len(names), 3.2), squeeze=False,
                             constrained_layout=True, sharey=True)
    for ax, name in zip(axes[0], names, strict=True):
        ok = episodes[name].loc[episodes[name]["success"], "state_id"].to_numpy()
        chosen = rng.choice(ok, size=min(n_max, len(ok)), replace=False) if len(ok) else []
        traj = trajectories[name]
        for sid in chosen:
            t = traj[traj["state_id"] == sid]
            ax.plot(1e3 * np.hypot(t["px"], t["py"]), 1e3 * t["pz"], lw=0.5, alpha=0.6)
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_title(f"{name.upper()} ({len(chosen)} of {len(ok)} successes)", fontsize=9)
        ax.set_xlabel("lateral offset [mm]")
    axes[0, 0].set_ylabel("tip height [mm]")
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)
