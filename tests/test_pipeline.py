"""DVC end to end on small params, in a temporary copy of the repository.

Checks that ``dvc repro`` builds every stage of the expanded tables, that a second
run does nothing, that a parameter change reruns exactly the stages downstream of it
(one experiment's diameter: that evaluation and the report), that adding an
experiment is one table entry, that recordings converted from real capture files run
through the data path, and that stage commands run the code of the copy they run in
(as ``dvc exp run --queue`` workspaces need).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml

from conftest import REPO

pytestmark = pytest.mark.pipeline

SMALL = {"demos": {"n_demos": 3, "duration_min_s": 2.0, "duration_max_s": 3.0},
         "touch": {"n_demos": 2, "max_draws": 4, "workers": 1},
         "align": {"n_points": 60}, "models": {"n_basis": 8}, "check": {"n_states": 20},
         "augment": {"n_starts": 10, "max_steps": 60},
         "train": {"eval_every": 20, "plateau_steps": 20, "patience": 40,
                   "max_gradient_steps": 60, "batch_size": 128, "seeds": 2, "workers": 1},
         "sim": {"max_steps": 40},
         "eval": {"n_episodes": 3, "workers": 1},  # one core: scripts/test.sh runs 2 pytest workers
         "contact_augment": {"n_starts": 6},
         "robustness": {"n_episodes": 2, "factors": {"errors.hole_lateral_m": [0.0, 0.0005],
                                                     "parts.peg_diameter_m": [0.02, 0.015]},
                        "controllers": ["exp_1", "exp_3", "exp_4", "scripted", "exp_6",
                                        "exp_6_skill", "tap_and_step"],
                        "every_seed": ["exp_1", "exp_3", "exp_6"],
                        "factor_controllers": {"parts.peg_diameter_m": ["exp_1", "exp_3",
                                                                        "exp_4", "scripted"]},
                        "compare": {"exp_6": ["exp_1", "tap_and_step"]}}}


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    env.pop("PYTHONPATH", None)
    env["DVC_NO_ANALYTICS"] = "1"
    for who in ("AUTHOR", "COMMITTER"):
        env[f"GIT_{who}_NAME"] = "pipeline test"
        env[f"GIT_{who}_EMAIL"] = "test@localhost"
    return env


def _process(cwd: Path, cmd: tuple[str, ...], **env: str) -> subprocess.CompletedProcess:
    proc = subprocess.run(cmd, cwd=cwd, env={**_env(), **env}, capture_output=True, text=True)
    if proc.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} failed:\n{proc.stdout}\n{proc.stderr}")
    return proc


def _run(cwd: Path, *cmd: str) -> str:
    proc = _process(cwd, cmd)
    return proc.stdout + proc.stderr


def _run_columns(cwd: Path, columns: int, *cmd: str) -> str:
    """The standard output of ``cmd`` in a terminal ``columns`` wide (rich reads
    ``COLUMNS``)."""
    return _process(cwd, cmd, COLUMNS=str(columns)).stdout


def _ran(output: str) -> set[str]:
    return set(re.findall(r"Running stage '([^']+)'", output))


def _edit_params(repo: Path, edit) -> None:
    path = repo / "params.yaml"
    data = yaml.safe_load(path.read_text())
    edit(data)
    path.write_text(yaml.safe_dump(data, sort_keys=False))


def _set_params(repo: Path, changes: dict) -> None:
    def edit(data):
        for section, values in changes.items():
            data[section].update(values)

    _edit_params(repo, edit)


def _changed(repo: Path) -> set[str]:
    """The stages ``dvc status`` finds changed: those whose own dependencies changed."""
    return set(json.loads(_process(repo, ("dvc", "status", "--json")).stdout or "{}"))


def _stages(repo: Path) -> set[str]:
    out = _run(repo, "dvc", "stage", "list", "--name-only")
    return set(out.split())


def _copy_repo(dest: Path) -> Path:
    """A git + DVC copy of this repository: tracked files, and untracked code and config.

    Untracked files under the artefact folders (data, models, reports) are outputs of
    the workspace's own runs and stay behind.
    """
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=REPO,
                           capture_output=True, text=True, check=True).stdout.split()
    tracked = set(subprocess.run(["git", "ls-files"], cwd=REPO, capture_output=True, text=True,
                                 check=True).stdout.split())
    artefacts = ("data/", "models/", "reports/", ".dvc/tmp")
    for name in files:
        src = REPO / name
        if src.is_file() and (name in tracked or not name.startswith(artefacts)):
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / name)
    _set_params(dest, SMALL)
    _run(dest, "git", "init", "-q")
    _run(dest, "git", "add", "-A")
    _run(dest, "git", "commit", "-q", "-m", "copy")
    return dest


def _shared_root(tmp_path_factory) -> Path:
    """A folder every xdist worker of this session sees (the parent of the workers' own
    temporary folders), or this process's temporary folder without xdist."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


def built_copy(tmp_path_factory, name: str) -> tuple[Path, str]:
    """A copy of the small pipeline after its first ``dvc repro``, and that run's output.

    The pipeline is built once per test session, by whichever module asks first (another
    one waits on a file lock), in a copy of the repository (:func:`_copy_repo`); each
    module then gets a copy of that build of its own (git, DVC cache and outputs). With
    ``scripts/test.sh``'s two workers, ``tests/conftest.py`` runs this module first and
    tests/test_pipeline_experiments.py last, so the build is ready when the second asks.
    """
    from filelock import FileLock

    root = _shared_root(tmp_path_factory)
    built, log = root / "small-pipeline" / "repo", root / "small-pipeline-repro.txt"
    with FileLock(str(root / "small-pipeline.lock")):
        if not log.exists():
            shutil.rmtree(built.parent, ignore_errors=True)
            _copy_repo(built)
            log.write_text(_run(built, "dvc", "repro"))
    dest = tmp_path_factory.mktemp(name) / "repo"
    shutil.copytree(built, dest, symlinks=True)
    return dest, log.read_text()


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> tuple[Path, str]:
    return built_copy(tmp_path_factory, "pipeline")


@pytest.fixture(scope="module")
def repo(built) -> Path:
    return built[0]


def test_repro_builds_everything_then_nothing(built):
    repo, out = built  # the first dvc repro's output: every stage ran
    stages = _stages(repo)
    assert {"align@default", "align@literal", "train@exp_3", "evaluate_policy@gen_1",
            "evaluate_skill@exp_4_trajectory", "evaluate_reference@scripted", "robustness",
            "report"} <= stages
    assert _ran(out) == stages
    assert "Data and pipelines are up to date" in _run(repo, "dvc", "status")
    geo = pd.read_parquet(repo / "data" / "features" / "geometric.parquet")
    assert geo["demo"].nunique() == 3
    table = json.loads((repo / "reports" / "success_table.json").read_text())
    assert set(table["exp_1"]) == {"impedance", "position"}
    assert len(table["exp_1"]["impedance"]["per_seed"]) == 2
    assert table["exp_4"]["impedance"]["n_episodes"] == 3  # eval.n_episodes, one skill
    assert table["exp_1"]["position"]["n_episodes"] == 3 * 2  # and each of 2 seeds
    assert {"exp_6", "exp_6_dart", "exp_6_naive", "exp_6_skill", "tap_and_step", "spiral",
            "tilted"} <= set(table)
    assert {"relabel_contact@exp_6", "train_dagger@exp_6"} <= stages  # EXP_6's DAgger round
    assert len(table["exp_6"]["impedance"]["per_seed"]) == 2
    assert (repo / "models" / "contact").is_dir()
    robust = json.loads((repo / "reports" / "robustness.json").read_text())
    assert set(robust) == set(SMALL["robustness"]["controllers"])
    assert "parts.peg_diameter_m" not in robust["exp_6"]  # its factor's subset leaves it out
    point = robust["exp_1"]["errors.hole_lateral_m"][1]
    assert point["n"] == 2  # two seeds share the states
    assert len(point["per_seed"]) == 2
    assert robust["exp_3"]["errors.hole_lateral_m"][1]["n"] == 2  # seed 0 on every state
    assert [p["level"] for p in robust["scripted"]["parts.peg_diameter_m"]] == [0.02, 0.015]
    train = json.loads((repo / "models" / "policies" / "exp_1" / "training.json").read_text())
    assert [s["stop_step"] <= 60 for s in train["seeds"]] == [True, True]
    assert "| EXP_4 (trajectory)" in (repo / "reports" / "report.md").read_text()
    assert _ran(_run(repo, "dvc", "repro")) == set()


def test_param_changes_rerun_exactly_the_downstream_stages(repo):
    """A parameter change reruns the stages that read it and, through their outputs, the
    stages downstream of those, and nothing else. Three changes run through for real: one
    experiment's cell (that evaluation and the report), a reading's DTW distance (its whole
    chain, five levels deep) and the engine settings (nothing). The broad ones are
    checked by what ``dvc status`` finds changed, the stages that declare them: training
    (tests/test_pipeline_experiments.py retrains for real) and the episode count (the first test
    checks it arrives); the head of the pipeline (smoothing) runs for real as far as the
    features, then the status names the next layer."""
    _run(repo, "dvc", "repro")
    stages = _stages(repo)
    evaluations = {s for s in stages if s.startswith("evaluate_")}

    _edit_params(repo, lambda d: d["experiments"]["policy"]["gen_1"].update(
        cell={"parts.peg_diameter_m": 0.012}))
    assert _ran(_run(repo, "dvc", "repro")) == {"evaluate_policy@gen_1", "report"}
    metrics = json.loads((repo / "reports" / "eval" / "gen_1" / "impedance.json").read_text())
    assert metrics["peg_diameter_m"] == 0.012

    # alpha out of the literal DTW distance: a different alignment, so different models
    _edit_params(repo, lambda d: d["readings"]["literal"].update(use_alpha=False))
    literal = {s for s in stages if s.endswith("@literal")} | {
        "augment@exp_1_literal", "train@exp_1_literal", "evaluate_policy@exp_1_literal",
        "evaluate_skill@exp_4_literal", "evaluate_skill@exp_5_literal", "report"}
    assert _ran(_run(repo, "dvc", "repro")) == literal

    engine = {"eval": {"workers": 2, "executor": "process"}, "train": {"workers": 2},
              "touch": {"workers": 2}}  # how many processes, not what they compute
    _set_params(repo, engine)
    assert _changed(repo) == set()
    assert _ran(_run(repo, "dvc", "repro")) == set()
    _set_params(repo, {section: {"workers": SMALL[section]["workers"]} for section in engine})

    trains = {s for s in stages if s.startswith(("train@", "train_contact@", "train_dagger@"))}
    for section, key, value, readers in (("train", "max_gradient_steps", 50, trains),
                                         ("eval", "n_episodes", 4, evaluations)):
        before = yaml.safe_load((repo / "params.yaml").read_text())[section][key]
        _set_params(repo, {section: {key: value}})
        assert _changed(repo) == readers, key
        _set_params(repo, {section: {key: before}})
    assert _changed(repo) == set()

    window = yaml.safe_load((repo / "params.yaml").read_text())["transforms"]["smoothing_window_s"]
    _set_params(repo, {"transforms": {"smoothing_window_s": window + 0.05}})
    assert _changed(repo) == {"transforms", "transforms_touch"}
    head = {"transforms", "features", "transforms_touch", "features_touch"}
    assert _ran(_run(repo, "dvc", "repro", "features", "features_touch")) == head
    assert _changed(repo) == {"align@default", "align@literal", "augment@exp_1",
                              "augment@exp_1_literal", "augment@exp_2", "augment@exp_3",
                              "augment_contact@exp_6_dart", "augment_contact@exp_6_naive",
                              "contact_models", "touch_figures"}
    _set_params(repo, {"transforms": {"smoothing_window_s": window}})
    # back: the transforms rerun (their report.json is git-tracked, cache: false, and DVC
    # never restores such a stage from its run cache), the features are restored from
    # it (every output cached), and nothing follows
    assert _ran(_run(repo, "dvc", "repro")) == {"transforms", "transforms_touch"}
    assert _changed(repo) == set()


def test_adding_an_experiment_is_one_table_entry(repo):
    _run(repo, "dvc", "repro")

    def add(data):
        entry = dict(data["experiments"]["skill"]["exp_5_trajectory"], reading="literal",
                     description="EXP_5 trajectory, paper read literally")
        data["experiments"]["skill"]["exp_5_trajectory_literal"] = entry

    _edit_params(repo, add)
    assert "evaluate_skill@exp_5_trajectory_literal" in _stages(repo)
    assert _ran(_run(repo, "dvc", "repro")) == {"evaluate_skill@exp_5_trajectory_literal",
                                                "report"}
    metrics = json.loads((repo / "reports" / "eval" / "exp_5_trajectory_literal"
                          / "impedance.json")
                         .read_text())
    assert (metrics["experiment"], metrics["reading"], metrics["control_mode"]) == (
        "exp_5", "literal", "impedance")
    assert "| EXP_5 (trajectory literal)" in (repo / "reports" / "report.md").read_text()


def test_adding_a_robustness_factor_is_one_params_entry(repo):
    """A dotted key of the cell and its levels, and nothing else: the study runs it."""
    _run(repo, "dvc", "repro")
    _edit_params(repo, lambda d: d["robustness"]["factors"].update(
        {"sim.friction": [0.6], "errors.hole_tilt_rad": [0.0, 0.02]}))
    assert _ran(_run(repo, "dvc", "repro")) == {"robustness", "report"}
    robust = json.loads((repo / "reports" / "robustness.json").read_text())
    for key in ("exp_1", "scripted"):
        assert [p["level"] for p in robust[key]["sim.friction"]] == [0.6]
        assert [p["level"] for p in robust[key]["errors.hole_tilt_rad"]] == [0.0, 0.02]
    assert "friction coefficient (`sim.friction`)" in (repo / "reports" / "report.md").read_text()


def test_converted_real_captures_run_through_the_data_path(repo, tmp_path):
    """Recordings made of real Motive marker trajectories, in the Motive format, as
    ``demos.source``: ``dvc repro features`` reads them with the label map."""
    from test_capture import assemble_motive_recordings

    folder = repo / "data" / "recordings"
    before = set(folder.iterdir())
    assemble_motive_recordings(folder)
    _edit_params(repo, lambda d: d["demos"].update(
        source="data/recordings", format="auto",
        label_map="data/recordings/label_map.yaml"))
    try:
        out = _run(repo, "dvc", "repro", "features")
        assert _ran(out) == {"demos", "transforms", "features"}
        raw = sorted(p.name for p in (repo / "data" / "raw").glob("demo_*.csv"))
        assert raw == ["demo_take_a.csv", "demo_take_b.csv"]
        report = json.loads((repo / "data" / "poses" / "report.json").read_text())
        assert {v["status"] for v in report.values()} == {"kept"}
        geo = pd.read_parquet(repo / "data" / "features" / "geometric.parquet")
        assert geo["demo"].nunique() == 2
    finally:
        for p in set(folder.iterdir()) - before:
            p.unlink()
        _edit_params(repo, lambda d: d["demos"].update(source="synthetic", label_map=None))


def test_stage_commands_import_the_code_of_their_own_copy(repo):
    stage = repo / "src" / "peginhole" / "stages" / "demos.py"
    original = stage.read_text()
    stage.write_text(original + "\n(__import__('pathlib').Path('ran-copy-code')).touch()\n")
    try:
        _run(repo, "dvc", "repro", "-s", "demos")
        assert (repo / "ran-copy-code").exists()
    finally:
        stage.write_text(original)
        (repo / "ran-copy-code").unlink(missing_ok=True)
