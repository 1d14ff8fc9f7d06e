"""Params: the repository's params.yaml is complete and valid; bad values fail early."""

from __future__ import annotations

import pytest
import yaml

from peginhole.config import Params, load_params, params_from_dict, params_to_dict
from peginhole.errors import ParamsError

from conftest import REPO


def test_repository_params_load_and_list_every_key():
    params = load_params(REPO / "params.yaml")
    on_disk = yaml.safe_load((REPO / "params.yaml").read_text())
    assert {s: set(v) for s, v in on_disk.items()} == {
        s: set(v) for s, v in params_to_dict(params).items()}


def test_defaults_round_trip_through_dict():
    assert params_from_dict(params_to_dict(Params())) == Params()


@pytest.mark.parametrize(("data", "match"), [
    ({"demos": {"n_demos": 1}}, r"demos\.n_demos: expected an integer in \[2, 10000\] "
                                r"\(a ProMP needs at least 2 demonstrations\), found 1"),
    ({"demos": {"n_demos": 2.5}}, r"demos\.n_demos: expected an integer, found 2\.5"),
    ({"demos": {"rate_hz": "fast"}}, r"demos\.rate_hz: expected a number, found 'fast'"),
    ({"demos": {"tremor_band_hz": [5.0, 70.0]}}, r"demos\.tremor_band_hz: expected a band"),
    ({"demos": {"nd_demos": 3}}, r"demos\.nd_demos: expected one of \["),
    ({"demo": {"n_demos": 3}}, r"demo: expected one of the sections"),
    ({"parts": {"clearance_m": 0.0}}, r"parts\.clearance_m: expected a diametral clearance"),
    ({"parts": {"peg_diameter_m": 20.0}}, r"parts\.peg_diameter_m: expected a diameter in "
                                          r"\[0\.001, 0\.2\] m, found 20\.0"),
    ({"task_space": {"offset_min_m": 0.02, "offset_max_m": 0.01}},
     r"task_space\.offset_max_m: expected a length in \[offset_min_m, 0\.5\) m"),
    ({"transforms": {"long_gap": "ignore"}},
     r"transforms\.long_gap: expected 'drop' or 'split', found 'ignore'"),
    ({"transforms": {"smoothing_window_s": -1}}, r"transforms\.smoothing_window_s"),
    ({"base": {"seed": True}}, r"base\.seed: expected an integer, found True"),
])
def test_bad_params_name_key_expected_and_found(data, match):
    with pytest.raises(ParamsError, match=r"^params\.yaml: " + match):
        params_from_dict(data)


def test_load_params_reports_the_file(tmp_path):
    bad = tmp_path / "p.yaml"
    bad.write_text("demos:\n  n_demos: [\n")
    with pytest.raises(ParamsError, match=r"p\.yaml: syntax: expected valid YAML"):
        load_params(bad)
    with pytest.raises(ParamsError, match=r"missing\.yaml: file: expected a readable params file"):
        load_params(tmp_path / "missing.yaml")
