"""The metrics of one evaluated experiment under one control mode (pure functions).

Each ``reports/eval/<experiment>/<control_mode>.json`` holds :func:`summarise`'s
dictionary: the experiment's table entry, the pooled success rate over every seed
with its Wilson interval, the per-seed rates (BC experiments), the failure reasons and
the contact statistics of the successes.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from peginhole.config import ExperimentParams
from peginhole.reporting.stats import wilson_interval


def contact_statistics(episodes: pd.DataFrame) -> dict[str, Any]:
    """Share of the successes with contact, and their peak forces (median, p95), N."""
    ok = episodes[episodes["success"]]
    if not len(ok):
        return {"n_successes": 0, "share_with_contact": None, "peak_force_median_n": None,
                "peak_force_p95_n": None, "mean_contact_force_median_n": None}
    touched = ok["contact_steps"] > 0
    return {"n_successes": len(ok), "share_with_contact": float(touched.mean()),
            "peak_force_median_n": float(np.median(ok["peak_force_n"])),
            "peak_force_p95_n": float(np.percentile(ok["peak_force_n"], 95)),
            "mean_contact_force_median_n": float(np.median(ok.loc[touched,
                                                                  "mean_contact_force_n"]))
            if touched.any() else None}


def failure_reasons(episodes: pd.DataFrame) -> dict[str, int]:
    """Counts of the failure reasons, most frequent first."""
    reasons = episodes["failure_reason"].dropna()
    return {str(r): int(c) for r, c in reasons.value_counts().items()}


def summarise(key: str, e: ExperimentParams, mode: str, episodes: pd.DataFrame,
              seeded: bool) -> dict[str, Any]:
    """Metrics of one experiment under one control mode; ``episodes`` has a ``seed`` column.

    ``seeded``: a BC experiment, whose seeds are separate policies (``per_seed`` rates);
    otherwise ``per_seed`` is null.
    """
    n, k = len(episodes), int(episodes["success"].sum())
    low, high = wilson_interval(k, n)
    ok = episodes[episodes["success"]]
    per_seed = ([float(g["success"].mean()) for _, g in episodes.groupby("seed", sort=True)]
                if seeded else None)
    return {"key": key, "experiment": e.experiment, "controller": e.controller.value,
            "representation": e.representation.value if e.representation else None,
            "reading": e.reading, "control_mode": mode, "peg_diameter_m": e.peg_diameter_m,
            "description": e.description, "n_episodes": n, "successes": k,
            "success_rate": k / n if n else 0.0, "wilson_low": low, "wilson_high": high,
            "per_seed": per_seed, "n_seeds": int(episodes["seed"].nunique()),
            "mean_steps_to_success": float(ok["steps"].mean()) if len(ok) else None,
            "failure_reasons": failure_reasons(episodes),
            "contact": contact_statistics(episodes)}
