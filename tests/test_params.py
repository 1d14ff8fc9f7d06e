"""Params: params.yaml is complete, valid and equal to the code defaults; bad values and
bad table entries fail early with the key, what was expected and what was found."""

from __future__ import annotations

import pytest
import yaml

from peginhole.config import (
    ControllerKind,
    ControlMode,
    Params,
    load_params,
    params_from_dict,
    params_to_dict,
    section_defaults,
)
from peginhole.errors import ParamsError

from conftest import REPO, repo_params_dict

TABLES = ("readings", "datasets", "contact_datasets", "dagger_datasets", "experiments", "report")


def test_repository_params_load_and_equal_the_code_defaults():
    """Every section with defaults in code has them exactly as params.yaml writes them."""
    on_disk = yaml.safe_load((REPO / "params.yaml").read_text())
    defaults = section_defaults()
    assert set(on_disk) == set(defaults) | set(TABLES)
    for section, values in defaults.items():
        assert on_disk[section] == values, section
    params = load_params(REPO / "params.yaml")
    loaded = params_to_dict(params)
    for claim in loaded["report"]["claims"]:  # a claim without a margin leaves it out
        if claim["margin"] is None:
            del claim["margin"]
    for section in on_disk:
        if section != "experiments":
            assert loaded[section] == on_disk[section], section


def test_tables_and_their_axes():
    params = load_params(REPO / "params.yaml")
    assert set(params.readings) == {"default", "literal"}
    literal = params.method_for("literal")
    assert (literal.use_alpha, literal.final_target, literal.clip_gain, literal.max_back) == (
        True, "conditioned", False, -1)
    assert params.method_for("default") == params.method
    keys = [k for _, k, _ in params.experiments.items()]
    assert len(keys) == len(set(keys))
    exp_1 = params.experiments.get("exp_1")
    assert exp_1.controller is ControllerKind.POLICY
    assert params.eval.control_modes == (ControlMode.IMPEDANCE, ControlMode.POSITION)
    assert params.eval.headline_mode is ControlMode.IMPEDANCE
    gen_1 = params.experiments.get("gen_1")
    assert params.cell(changes=gen_1.cell).parts.peg_diameter_m == 0.010
    assert params.cell().parts == params.parts
    for group, key, e in params.experiments.items():
        if group == "policy" and e.dataset in params.wrench_datasets:
            assert e.obs_mode == "pose_wrench", key
        elif group == "policy":
            d = params.datasets[e.dataset]
            assert (e.representation, e.reading) == (d.representation, d.reading), key


def test_defaults_round_trip_through_dict():
    assert params_from_dict(params_to_dict(Params())) == Params()
    params = load_params(REPO / "params.yaml")
    assert params_from_dict(params_to_dict(params)) == params


@pytest.mark.parametrize(("data", "match"), [
    ({"demos": {"n_demos": 1}}, r"demos\.n_demos: expected an integer in \[2, 10000\] "
                                r"\(a ProMP needs at least 2 demonstrations\), found 1"),
    ({"demos": {"n_demos": 2.5}}, r"demos\.n_demos: expected an integer, found 2\.5"),
    ({"demos": {"rate_hz": "fast"}}, r"demos\.rate_hz: expected a number, found 'fast'"),
    ({"demos": {"tremor_band_hz": [5.0, 70.0]}}, r"demos\.tremor_band_hz: expected a band"),
    ({"demos": {"nd_demos": 3}}, r"demos\.nd_demos: expected one of \["),
    ({"demos": {"format": "trc"}}, r"demos\.format: expected one of 'auto', 'project', 'c3d'"),
    ({"demo": {"n_demos": 3}}, r"demo: expected one of the sections"),
    ({"parts": {"clearance_m": 0.0}}, r"parts\.clearance_m: expected a diametral clearance"),
    ({"parts": {"peg_diameter_m": 20.0}}, r"parts\.peg_diameter_m: expected a diameter in "
                                          r"\[0\.001, 0\.2\] m, found 20\.0"),
    ({"task_space": {"offset_min_m": 0.02, "offset_max_m": 0.01}},
     r"task_space\.offset_max_m: expected a length in \[offset_min_m, 0\.5\) m"),
    ({"transforms": {"long_gap": "ignore"}},
     r"transforms\.long_gap: expected one of 'drop', 'split', found 'ignore'"),
    ({"transforms": {"smoothing_window_s": -1}}, r"transforms\.smoothing_window_s"),
    ({"base": {"seed": True}}, r"base\.seed: expected an integer, found True"),
    ({"eval": {"headline_mode": "torque"}}, r"eval\.headline_mode: expected one of "
                                            r"'impedance', 'position', found 'torque'"),
    ({"eval": {"control_modes": ["position"]}}, r"eval\.headline_mode: expected one of "
                                                r"eval\.control_modes, found 'impedance'"),
    ({"eval": {"control_modes": ["position", "position"]}},
     r"eval\.control_modes: expected a non-empty list of distinct control modes"),
    ({"sim": {"controller": "impedance"}}, r"sim\.controller: expected one of \["),
    ({"train": {"plateau_steps": 100}}, r"train\.plateau_steps: expected an integer >= "
                                        r"eval_every \(steps\)"),
    ({"train": {"max_gradient_steps": 1000}}, r"train\.max_gradient_steps: expected an "
                                              r"integer >= patience"),
    ({"eval": {"executor": "ray"}}, r"eval\.executor: expected one of 'process', 'dask'"),
    ({"robustness": {"factors": {"errors.state_noise_pos_m": [0.0, -1.0]}}},
     r"robustness\.factors\.errors\.state_noise_pos_m\[1\]: expected a standard deviation "
     r"in \[0, 0\.01\] m, found -1\.0"),
    ({"robustness": {"factors": {"errors.hole_lateral": [0.0]}}},
     r"robustness\.factors\.errors\.hole_lateral\[0\]: expected a dotted key of a number of "
     r"the cell"),
    ({"robustness": {"factors": {"parts": [0.0]}}},
     r"robustness\.factors\.parts\[0\]: expected a dotted key of a number of the cell"),
])
def test_bad_params_name_key_expected_and_found(data, match):
    with pytest.raises(ParamsError, match=r"^params\.yaml: " + match):
        params_from_dict(data)


def _table_error(edit, match):
    data = repo_params_dict()
    edit(data)
    with pytest.raises(ParamsError, match=r"^params\.yaml: " + match):
        params_from_dict(data)


@pytest.mark.parametrize(("edit", "match"), [
    (lambda d: d["readings"].update(literl={"use_alfa": True}),
     r"readings\.literl\.use_alfa: expected one of \['clip_gain', 'clip_magnitudes'"),
    (lambda d: d["readings"]["literal"].update(stage_cov_floor=-1),
     r"readings\.literal\.stage_cov_floor: expected a standard deviation in \[0, 10\]"),
    (lambda d: d["readings"].update(policies={}), r"readings\.policies: expected a name other"),
    (lambda d: d["dagger_datasets"]["exp_6"].update(base="exp_6_naive"),
     r"dagger_datasets\.exp_6\.base: expected a contact_rollout dataset of contact_datasets "
     r"\['exp_6_dart'\] or an earlier key of dagger_datasets \[\], found 'exp_6_naive'"),
    (lambda d: d["contact_datasets"].update(exp_1={"labels": "contact_rollout"}),
     r"contact_datasets\.exp_1: expected a name not in datasets \(each writes"),
    (lambda d: d["dagger_datasets"].update(exp_3={"base": "exp_6_dart"}),
     r"dagger_datasets\.exp_3: expected a name not in datasets or contact_datasets"),
    (lambda d: d["datasets"]["exp_1"].update(reading="literl"),
     r"datasets\.exp_1\.reading: expected one of the readings \['default', 'literal'\], "
     r"found 'literl'"),
    (lambda d: d["datasets"]["exp_1"].update(labels="demo"),
     r"datasets\.exp_1\.labels: expected one of 'knowledge', 'demo_target'"),
    (lambda d: d["experiments"]["policy"]["exp_1"].update(dataset="exp_9"),
     r"experiments\.policy\.exp_1\.dataset: expected one of the datasets"),
    (lambda d: d["experiments"]["policy"]["gen_1"].update(reading="literal"),
     r"experiments\.policy\.gen_1\.reading: expected 'default' \(the reading of dataset exp_1\)"),
    (lambda d: d["experiments"]["skill"]["exp_4"].update(controller="policy"),
     r"experiments\.skill\.exp_4\.controller: expected one of 'knowledge', 'trajectory'"),
    (lambda d: d["experiments"]["skill"]["exp_4"].update(reading="literl"),
     r"experiments\.skill\.exp_4\.reading: expected one of the readings"),
    (lambda d: d["experiments"]["policy"]["exp_2"].update(cell={"parts.peg_diameter_m": 0.5}),
     r"experiments\.policy\.exp_2\.cell\.parts\.peg_diameter_m: expected a diameter in "
     r"\[0\.001, 0\.2\] m, found 0\.5"),
    (lambda d: d["experiments"]["policy"]["exp_2"].update(cell={"parts.diameter": 0.01}),
     r"experiments\.policy\.exp_2\.cell\.parts\.diameter: expected a dotted key of a "
     r"number of the cell"),
    (lambda d: d["experiments"]["policy"]["exp_2"].update(cell={"parts.depth_m": "deep"}),
     r"experiments\.policy\.exp_2\.cell\.parts\.depth_m: expected a number, found 'deep'"),
    (lambda d: d["report"]["claims"][0].update(b="exp_9"),
     r"report\.claims\[0\]: expected keys of experiments"),
    (lambda d: d["report"].update(rollouts=["exp_1", "exp_7"]),
     r"report\.rollouts: expected keys of experiments"),
    (lambda d: d["experiments"]["policy"]["exp_2"].pop("description"),
     r"experiments\.policy\.exp_2\.description: expected a value \(no default\)"),
    (lambda d: d["experiments"]["skill"].update(exp_1=d["experiments"]["skill"]["exp_4"]),
     r"experiments\.skill\.exp_1: expected a key used once across the groups"),
    (lambda d: d["robustness"].update(controllers=["exp_1", "exp_9"], every_seed=["exp_1"],
                                      factor_controllers={}, compare={}),
     r"robustness\.controllers: expected keys of experiments"),
    (lambda d: d["robustness"].update(compare={"exp_6": ["exp_9"]}),
     r"robustness\.compare: expected keys of experiments"),
    (lambda d: d["robustness"]["factor_controllers"].update({"sim.frction": ["exp_1"]}),
     r"robustness\.factor_controllers\.sim\.frction: expected a key of robustness\.factors"),
])
def test_bad_table_entries(edit, match):
    _table_error(edit, match)


def test_load_params_reports_the_file(tmp_path):
    bad = tmp_path / "p.yaml"
    bad.write_text("demos:\n  n_demos: [\n")
    with pytest.raises(ParamsError, match=r"p\.yaml: syntax: expected valid YAML"):
        load_params(bad)
    with pytest.raises(ParamsError, match=r"missing\.yaml: file: expected a readable params file"):
        load_params(tmp_path / "missing.yaml")
