"""A rebuild's report against the committed one (peginhole.reporting.rebuild)."""

from __future__ import annotations

import copy
import json
import shutil
from pathlib import Path

import pytest

from peginhole.config import ClaimParams
from peginhole.errors import InputError
from peginhole.reporting.rebuild import (
    main,
    robustness_checks,
    table_checks,
    verdict_checks,
)

CLAIMS = (ClaimParams(a="exp_1", b="exp_3", kind="better", margin=0.10,
                      text="EXP_1 beats EXP_3, only slightly"),)
TABLE = {
    "exp_1": {"impedance": {"success_rate": 0.92, "interval_low": 0.89,
                            "interval_high": 0.95, "n_episodes": 2500,
                            "per_seed": [0.9, 0.93, 0.92, 0.94, 0.91]}},
    "exp_3": {"impedance": {"success_rate": 0.15, "interval_low": 0.05,
                            "interval_high": 0.25, "n_episodes": 2500,
                            "per_seed": [0.1, 0.2, 0.15, 0.05, 0.25]}},
}
COMPARISONS = {"impedance": [{
    "a": "exp_1", "b": "exp_3", "rate_a": 0.92, "rate_b": 0.15, "difference": 0.77,
    "difference_low": 0.65, "difference_high": 0.87, "only_a": 1900, "only_b": 20,
    "better": "exp_1", "p_value": 1e-9, "p_holm": 1e-9, "significant": True}]}
ROBUSTNESS = {"exp_1": {"errors.hole_lateral_m": [
    {"level": 0.0, "success_rate": 0.94, "interval_low": 0.9, "interval_high": 0.97},
    {"level": 0.001, "success_rate": 0.0, "interval_low": 0.0, "interval_high": 0.0}]}}


def _reports(folder: Path, table=TABLE, comparisons=COMPARISONS, robustness=ROBUSTNESS
             ) -> Path:
    folder.mkdir(parents=True)
    for name, doc in (("success_table.json", table), ("comparisons.json", comparisons),
                      ("robustness.json", robustness)):
        (folder / name).write_text(json.dumps(doc))
    return folder


def test_a_report_against_itself_keeps_everything(tmp_path):
    a = _reports(tmp_path / "a")
    rates = table_checks(a, a) + robustness_checks(a, a)
    assert len(rates) == 4
    assert all(r.inside and r.committed_inside_rebuilt for r in rates)
    claims, comps = verdict_checks(a, a, CLAIMS, "impedance")
    assert [c.committed for c in claims] == ["direction supported, size not supported"]
    assert all(c.same for c in claims + comps)


def test_a_rate_outside_its_committed_interval_is_found(tmp_path):
    a = _reports(tmp_path / "a")
    moved = copy.deepcopy(TABLE)
    moved["exp_3"]["impedance"].update(success_rate=0.27, interval_low=0.2,
                                       interval_high=0.35)
    b = _reports(tmp_path / "b", table=moved)
    by_row = {r.where: r for r in table_checks(a, b)}
    assert by_row["exp_1 impedance"].inside
    r = by_row["exp_3 impedance"]
    assert not r.inside  # 27 % against the committed [5, 25] %
    assert not r.committed_inside_rebuilt  # and 15 % outside the rebuild's [20, 35] %


def test_a_changed_claim_verdict_is_found(tmp_path):
    a = _reports(tmp_path / "a")
    closer = copy.deepcopy(COMPARISONS)
    # the difference's interval now straddles the 10-point margin: size not determined
    closer["impedance"][0].update(difference=0.1, difference_low=0.05,
                                  difference_high=0.15)
    b = _reports(tmp_path / "b", comparisons=closer)
    claims, comps = verdict_checks(a, b, CLAIMS, "impedance")
    assert claims[0].rebuilt == "direction supported, size not determined"
    assert not claims[0].same
    assert all(c.same for c in comps)  # still separated, exp_1 better


def test_the_command_exits_1_when_a_promise_breaks(tmp_path, capsys):
    a = _reports(tmp_path / "a")
    params = tmp_path / "params.yaml"
    shutil.copy(Path(__file__).parents[1] / "params.yaml", params)
    assert main([str(a), str(a), "--params", str(params)]) == 0
    moved = copy.deepcopy(ROBUSTNESS)
    moved["exp_1"]["errors.hole_lateral_m"][1]["success_rate"] = 0.02
    b = _reports(tmp_path / "b", robustness=moved)
    assert main([str(a), str(b), "--params", str(params)]) == 1
    out = capsys.readouterr().out
    assert "exp_1 errors.hole_lateral_m=0.001 | 0.0 % [0.0 %, 0.0 %] | 2.0 %" in out
    assert "NOT kept" in out


def test_a_missing_row_or_file_is_one_clear_error(tmp_path):
    a = _reports(tmp_path / "a")
    b = _reports(tmp_path / "b", table={"exp_1": TABLE["exp_1"]})
    with pytest.raises(InputError, match=r"success_table\.json.*row 'exp_3', mode "
                                         r"'impedance'.*missing"):
        table_checks(a, b)
    (b / "robustness.json").unlink()
    with pytest.raises(InputError, match=r"robustness\.json.*run the report stage"):
        robustness_checks(a, b)
    (b / "comparisons.json").write_text("{not json")
    with pytest.raises(InputError, match=r"comparisons\.json.*JSON"):
        verdict_checks(a, b, CLAIMS, "impedance")
