"""Wilson intervals and the report's text."""

from __future__ import annotations

import numpy as np
import pytest

from peginhole.reporting.report import markdown, ranking_text
from peginhole.reporting.stats import wilson_interval


def test_wilson_known_values_and_properties():
    low, high = wilson_interval(0, 10)
    assert low == 0.0
    assert high == pytest.approx(3.8415 / 13.8415, abs=1e-4)  # z^2 / (n + z^2)
    # oracle: the interval's ends solve (p_hat - p)^2 = z^2 p (1 - p) / n for p
    z, n, k = 1.959963984540054, 500, 450
    roots = np.sort(np.roots([1 + z * z / n, -(2 * k / n + z * z / n), (k / n) ** 2]).real)
    assert wilson_interval(k, n) == pytest.approx(tuple(roots), abs=1e-12)
    for k in (0, 3, 250, 497, 500):
        lo, hi = wilson_interval(k, 500)
        assert 0.0 <= lo <= k / 500 <= hi <= 1.0
    assert wilson_interval(5, 0) == (0.0, 1.0)
    narrow, wide = wilson_interval(90, 100), wilson_interval(9, 10)
    assert narrow[1] - narrow[0] < wide[1] - wide[0]


def _m(rate, lo, hi, d=0.02):
    return {"success_rate": rate, "wilson_low": lo, "wilson_high": hi, "peg_diameter_m": d,
            "mean_steps_to_success": 40.0, "failure_reasons": {"jam": 3}}


def test_ranking_and_table():
    metrics = {"exp_1": _m(0.95, 0.93, 0.97), "exp_3": _m(0.90, 0.87, 0.92),
               "exp_2": _m(0.5, 0.45, 0.55), "exp_4": _m(0.4, 0.36, 0.44),
               "exp_5": _m(0.41, 0.37, 0.45)}
    text = ranking_text(metrics)
    assert "Observed ranking: EXP_1 > EXP_3 > EXP_2 > EXP_5 > EXP_4" in text
    assert "EXP_1 is best, as in the paper." in text
    assert "EXP_5/EXP_4" in text
    md = markdown(metrics, ["figures/x.png"])
    assert "| EXP_1 | geometric ProMP + BC | 20 mm | 95.0% | [93.0%, 97.0%] | 40.0 | jam 3 |" in md
    assert "![x](figures/x.png)" in md
