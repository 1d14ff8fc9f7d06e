"""The evaluation report: tables per control mode, paired tests, the paper's claims.

Pure functions from the per-experiment metrics and episode tables to comparisons and
Markdown; the figures are in :mod:`peginhole.reporting.evaluation_plots`, the HTML page
in :mod:`peginhole.reporting.html`.

Every interval and test counts the seeds and the states (docs/evaluation.md): an
experiment's rate is resampled by the two-level bootstrap of
:func:`peginhole.evaluation.summary.replicates` (training seeds, then states). Every
experiment ran on the same states, and replicate ``b`` resamples the states the same
way for all of them, so the difference of two experiments is paired state by state,
while their seeds are resampled independently. A comparison reports the difference in
rate with its 95 % percentile interval and the two-sided p-value of "no difference"
from the bootstrap standard error; the p-values of one control mode are
Holm-adjusted. The exact McNemar counts of the discordant states (seeds pooled) are
shown for reference.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from peginhole.config import ClaimParams
from peginhole.evaluation.summary import replicates
from peginhole.maths.stats import bootstrap_p_value, holm, mcnemar_exact, percentile_interval
from peginhole.reporting.units import axis_label, display

ALPHA = 0.05


@dataclass(frozen=True)
class Result:
    """One experiment under one control mode: its metrics and its episodes."""

    key: str
    metrics: dict[str, Any]
    episodes: pd.DataFrame


def label(key: str, m: dict[str, Any]) -> str:
    """``EXP_4 (trajectory)``: the paper's name and the variant of the table key."""
    name = m["experiment"].upper()
    variant = key[len(m["experiment"]):].strip("_").replace("_", " ")
    return f"{name} ({variant})" if variant else name


def _outcomes(episodes: pd.DataFrame) -> pd.Series:
    """Per state, whether the majority of the seeds succeeded (for the discordant counts)."""
    return episodes.groupby("state_id")["success"].mean().sort_index() > 0.5


def compare(a: Result, b: Result, replicates: dict[str, np.ndarray]) -> dict[str, Any]:
    """Paired comparison of ``a`` and ``b`` (see the module doc); p not yet adjusted.

    ``replicates[key]`` are the bootstrap replicates of each experiment's rate, all with
    the same state resamples.
    """
    d = a.metrics["success_rate"] - b.metrics["success_rate"]
    diff = replicates[a.key] - replicates[b.key]
    ci = percentile_interval(d, diff)
    xa, xb = _outcomes(a.episodes), _outcomes(b.episodes)
    common = xa.index.intersection(xb.index)
    m = mcnemar_exact(xa.loc[common].to_numpy(), xb.loc[common].to_numpy())
    return {"a": a.key, "b": b.key, "rate_a": a.metrics["success_rate"],
            "rate_b": b.metrics["success_rate"], "difference": d, "difference_low": ci.low,
            "difference_high": ci.high, "only_a": m.only_a, "only_b": m.only_b,
            "better": a.key if d > 0 else b.key if d < 0 else None,
            "p_value": bootstrap_p_value(d, diff)}


def comparisons(results: dict[str, Result], base_seed: int) -> list[dict[str, Any]]:
    """Every pair of experiments of one control mode, with Holm-adjusted p-values."""
    keys = list(results)
    reps = {k: replicates(results[k].episodes, base_seed,
                          f"{k}/{results[k].metrics['control_mode']}") for k in keys}
    out = [compare(results[a], results[b], reps) for i, a in enumerate(keys)
           for b in keys[i + 1:]]
    for c, adjusted in zip(out, holm([c["p_value"] for c in out]), strict=True):
        c["p_holm"] = adjusted
        c["significant"] = adjusted < ALPHA
    return out


def find_comparison(comps: list[dict[str, Any]], a: str, b: str) -> dict[str, Any] | None:
    """The comparison of ``a`` and ``b`` in ``comps`` (either way round), or None."""
    for c in comps:
        if {c["a"], c["b"]} == {a, b}:
            return c
    return None


def ranking(results: dict[str, Result], comps: list[dict[str, Any]],
            keys: list[str]) -> str:
    """``EXP_1 ≈ EXP_4 > EXP_3``: ``keys`` by pooled rate; ``>`` where the paired test
    between neighbours is significant, ``≈`` where it is not."""
    ordered = sorted(keys, key=lambda k: -results[k].metrics["success_rate"])
    text = label(ordered[0], results[ordered[0]].metrics)
    for prev, k in itertools.pairwise(ordered):
        c = find_comparison(comps, prev, k)
        text += " > " if c and c["significant"] else " ≈ "
        text += label(k, results[k].metrics)
    return text


def _direction(c: dict[str, Any], a: str) -> str:
    if not c["significant"]:
        return "not separated"
    return "supported" if c["better"] == a else "contradicted"


def claim_verdict(claim: ClaimParams, c: dict[str, Any]) -> str:
    """The verdict on one claim from its comparison ``c`` (oriented either way).

    ``better``: the direction is supported, contradicted or not separated (the Holm-
    adjusted paired test); with a margin, the size is supported when the difference's
    95 % interval lies at or below it, not supported when it lies above, and not
    determined otherwise. ``same``: with a margin, supported when the interval lies
    within ±margin, not supported when it lies wholly outside, not determined
    otherwise; without one, consistent unless the test separates them.
    """
    sign = 1.0 if c["a"] == claim.a else -1.0
    low, high = sorted((sign * c["difference_low"], sign * c["difference_high"]))
    m = claim.margin
    if claim.kind == "same":
        if m is None:
            return "not supported" if c["significant"] else "consistent"
        if -m <= low and high <= m:
            return "supported (within the margin)"
        if high < -m or low > m:
            return "not supported (beyond the margin)"
        return "not determined (the interval crosses the margin)"
    direction = f"direction {_direction(c, claim.a)}"
    if m is None:
        return direction
    size = ("supported" if high <= m else "not supported" if low > m else "not determined")
    return f"{direction}, size {size}"


def claim_verdicts(results: dict[str, Result], comps: list[dict[str, Any]],
                   claims: tuple[ClaimParams, ...]) -> list[str]:
    """One sentence per claim of the paper (``report.claims``): what the paired tests say
    about it, then a summary count of the directions."""
    lines, counts = [], {}
    for claim in claims:
        c = find_comparison(comps, claim.a, claim.b)
        if c is None:
            continue
        sign = 1.0 if c["a"] == claim.a else -1.0
        ra, rb = (results[claim.a].metrics["success_rate"],
                  results[claim.b].metrics["success_rate"])
        low, high = sorted((sign * c["difference_low"], sign * c["difference_high"]))
        stats = (f"{100 * ra:.1f}% vs {100 * rb:.1f}%, difference {100 * (ra - rb):+.1f} "
                 f"points [{100 * low:+.1f}, {100 * high:+.1f}], Holm p = {c['p_holm']:.3g}"
                 + (f", margin {100 * claim.margin:.0f} points" if claim.margin else ""))
        verdict = claim_verdict(claim, c)
        key = verdict.split(",")[0].split(" (")[0]
        counts[key] = counts.get(key, 0) + 1
        lines.append(f"- {claim.text}: **{verdict}** ({stats}).")
    if lines:
        lines.append("")
        lines.append(f"Of the paper's {sum(counts.values())} claims tested here: " + ", ".join(
            f"{n} {v}" for v, n in sorted(counts.items())) + ".")
    return lines


def _pct(v: float | None) -> str:
    return "-" if v is None else f"{100 * v:.1f}%"


HEADER = ["experiment", "controller", "reading", "peg", "success", "95% (seeds, states)",
          "95% Wilson (episodes)", "per seed", "mean steps", "main failures",
          "contact (successes)", "filtered peak (successes)"]


def filtered_peaks(episodes: pd.DataFrame) -> str:
    """``median / p95 N`` of the successes' peak filtered contact force (the control
    step's mean force, on which the force limit acts), or ``-`` without successes."""
    ok = episodes.loc[episodes["success"].astype(bool), "peak_filtered_force_n"]
    if ok.empty:
        return "-"
    return f"{ok.median():.0f} / {ok.quantile(0.95):.0f} N"


def table_rows(results: dict[str, Result]) -> list[list[str]]:
    rows = []
    for key, r in results.items():
        m = r.metrics
        failures = ", ".join(f"{k} {v}" for k, v in list(m["failure_reasons"].items())[:3]) or "-"
        seeds = m["per_seed"]
        per_seed = "-" if not seeds else (f"{100 * min(seeds):.1f}-{100 * max(seeds):.1f}% "
                                          f"({len(seeds)})")
        c = m["contact"]
        contact = "-" if not c["n_successes"] else (
            f"{_pct(c['share_with_contact'])}, peak {c['peak_force_median_n']:.0f} / "
            f"{c['peak_force_p95_n']:.0f} N")
        steps = m["mean_steps_to_success"]
        rows.append([label(key, m), m["description"], m["reading"] or "-",
                     f"{1e3 * m['peg_diameter_m']:.0f} mm", _pct(m["success_rate"]),
                     f"[{_pct(m['interval_low'])}, {_pct(m['interval_high'])}]",
                     f"[{_pct(m['wilson_low'])}, {_pct(m['wilson_high'])}]", per_seed,
                     "-" if steps is None else f"{steps:.1f}", failures, contact,
                     filtered_peaks(r.episodes)])
    return rows


def markdown_table(header: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header),
            *("| " + " | ".join(r) + " |" for r in rows)]


def comparison_rows(comps: list[dict[str, Any]], results: dict[str, Result],
                    claims: tuple[ClaimParams, ...]) -> list[list[str]]:
    """The comparisons of neighbours in the ranking and of the paper's claims."""
    keys = sorted(results, key=lambda k: -results[k].metrics["success_rate"])
    wanted = {frozenset(p) for p in itertools.pairwise(keys)}
    wanted |= {frozenset((c.a, c.b)) for c in claims}
    rows = []
    for c in comps:
        if frozenset((c["a"], c["b"])) not in wanted:
            continue
        la, lb = label(c["a"], results[c["a"]].metrics), label(c["b"], results[c["b"]].metrics)
        rows.append([f"{la} vs {lb}",
                     f"{100 * c['difference']:+.1f} [{100 * c['difference_low']:+.1f}, "
                     f"{100 * c['difference_high']:+.1f}]", f"{c['only_a']}:{c['only_b']}",
                     f"{c['p_value']:.3g}", f"{c['p_holm']:.3g}",
                     (label(c["better"], results[c["better"]].metrics) + " better")
                     if c["significant"] else "not separated"])
    return rows


COMPARISON_HEADER = ["comparison", "difference, points [95%]",
                     "discordant states (A only : B only)", "p", "p (Holm)", "verdict"]


def markdown(by_mode: dict[str, dict[str, Result]], comps: dict[str, list[dict[str, Any]]],
             ranked: list[str], claims: tuple[ClaimParams, ...], headline: tuple[str, str],
             figures: list[str], extra: list[str], notes: dict[str, str] | None = None) -> str:
    """The report in Markdown: per control mode (the headline mode first) a table, the
    tests, the ranking of the ``ranked`` experiments and the verdicts on ``claims``;
    ``headline`` is the headline mode and the reason for it (``eval.headline_mode``,
    ``eval.headline_reason``)."""
    mode, reason = headline
    out = ["# Peg-in-hole: evaluation report", "",
           f"Headline control mode: **{mode}** (`eval.headline_mode`), because {reason}; "
           "the robustness study runs under it. The other modes' tables follow it.", "",
           "Success rates in PyBullet on the same seeded initial states for every experiment "
           "(docs/evaluation.md). BC experiments pool every training seed. The interval "
           "counts the seeds and the states: a two-level bootstrap (seeds, then states) of "
           "the pooled rate; the Wilson interval beside it counts only episodes and is too "
           "narrow where the seeds differ. Comparisons are paired bootstrap tests of the "
           "difference (the same state resamples for both), Holm-adjusted per control "
           "mode. Contact of the "
           "successes: the share that touched the block, and the median / p95 of their "
           "raw peak contact force (one 1 ms physics step, impact spikes included) and of "
           "their filtered peak (the 17 ms control step's mean force, on which the "
           "force limit, sim.force_limit_n, acts).", ""]
    for m in sorted(by_mode, key=lambda k: k != mode):
        results = by_mode[m]
        out += [f"## Control mode: {m}", ""]
        out += markdown_table(HEADER, table_rows(results))
        out += ["", *(f"- {label(k, results[k].metrics)}: {text}."
                      for k, text in (notes or {}).items() if k in results)]
        present = [k for k in ranked if k in results]
        out += ["", f"**Ranking ({m})**: {ranking(results, comps[m], present)} "
                "(`>`: separated by the paired test, `≈`: not separated).", "",
                "Paired comparisons (ranking neighbours and the paper's claims):", ""]
        out += markdown_table(COMPARISON_HEADER, comparison_rows(comps[m], results, claims))
        out += ["", "The paper's claims under this control mode:", ""]
        out += [*claim_verdicts(results, comps[m], claims), ""]
    out += extra
    for f in figures:
        out += [f"![{f.rsplit('/', 1)[-1].rsplit('.', 1)[0]}]({f})", ""]
    return "\n".join(out)


def robustness_section(result: dict[str, dict[str, list[dict[str, Any]]]], mode: str,
                       figure: str) -> list[str]:
    """Markdown of the robustness study: one table a factor, one column a controller."""
    out = ["## Robustness", "",
           f"Success ({mode} control) with each factor varied alone from the nominal cell, "
           "the same seeded states for every controller at a point; policy experiments pool "
           "their seeds. 95% intervals over seeds and states in brackets.", "",
           f"![robustness]({figure})", ""]
    for factor in dict.fromkeys(f for curves in result.values() for f in curves):
        controllers = [c for c in result if factor in result[c]]
        _, _, scale = display(factor)
        header = [f"{axis_label(factor)} (`{factor}`)"]
        header += [c.upper() for c in controllers]
        rows = []
        for i, point in enumerate(result[controllers[0]][factor]):
            row = [f"{scale * point['level']:g}"]
            for c in controllers:
                p = result[c][factor][i]
                row.append(f"{_pct(p['success_rate'])} [{_pct(p['interval_low'])}, "
                           f"{_pct(p['interval_high'])}] (n {p['n']})")
            rows.append(row)
        out += [*markdown_table(header, rows), ""]
    return out


def robustness_comparison_section(paired: list[dict[str, Any]]) -> list[str]:
    """Markdown of the robustness study's paired tests: per compared row and factor, one
    line a level, one column an opponent: the difference in success rate with its 95%
    interval over seeds and states and the Holm-adjusted p, and the median steps to
    success of both."""
    if not paired:
        return []
    out = ["### Paired tests at every level", "",
           "The same states at every point: the difference in success rate (points) with "
           "its 95% interval over seeds and states, the Holm-adjusted p-value over all the "
           "study's tests, and the median control steps to success of each side.", ""]
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for c in paired:
        groups.setdefault((c["a"], c["factor"]), []).append(c)
    for (a, factor), cs in groups.items():
        _, _, scale = display(factor)
        opponents = list(dict.fromkeys(c["b"] for c in cs))
        header = [f"{axis_label(factor)}"] + [f"{a.upper()} − {b.upper()}" for b in opponents]
        levels = list(dict.fromkeys(c["level"] for c in cs))
        rows = []
        for level in levels:
            row = [f"{scale * level:g}"]
            for b in opponents:
                c = next(x for x in cs if x["b"] == b and x["level"] == level)
                steps = "/".join("–" if v is None else f"{v:.0f}"
                                 for v in (c["median_steps_a"], c["median_steps_b"]))
                row.append(f"{100 * c['difference']:+.1f} [{100 * c['difference_low']:+.1f}, "
                           f"{100 * c['difference_high']:+.1f}], p {c['p_holm']:.2g}; "
                           f"steps {steps}")
            rows.append(row)
        out += [f"**{a.upper()}**, `{factor}`:", "", *markdown_table(header, rows), ""]
    return out


def check_section(checks: dict[str, dict[str, dict[str, Any]]]) -> list[str]:
    """Markdown of the kinematic check (``reports/check/<reading>.json``): per reading and
    representation, the clean insertions and misaligned entries of the knowledge action
    with perfect tracking and no contact."""
    rows = [[reading, rep, _pct(m["clean_insertion_rate"]), _pct(m["misaligned_entry_rate"]),
             str(m["n_stages"]), str(m["n_states"])]
            for reading, by_rep in checks.items() for rep, m in by_rep.items()]
    return ["## Kinematic check of the knowledge action", "",
            "Closed loop with perfect tracking and no contact, from seeded task-space states "
            "(docs/readings.md): clean insertions reach full depth centred and aligned and "
            "never enter misaligned.", "",
            *markdown_table(["reading", "representation", "clean insertions",
                             "misaligned entries", "stages", "states"], rows), ""]
