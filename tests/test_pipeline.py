"""DVC end to end on small params, in a temporary copy of the repository.

Checks that ``dvc repro`` builds every stage, that a second run does nothing, that a
parameter change reruns exactly the stages downstream of it, and that stage commands
run the code of the copy they run in (as ``dvc exp run --queue`` workspaces need).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
import yaml

from conftest import REPO

pytestmark = pytest.mark.pipeline

SMALL = {"demos": {"n_demos": 3, "duration_min_s": 2.0, "duration_max_s": 3.0},
         "align": {"n_points": 60}, "models": {"n_basis": 8}, "check": {"n_states": 20},
         "augment": {"n_starts": 10, "max_steps": 60},
         "train": {"max_epochs": 3, "patience": 2, "batch_size": 128},
         "eval": {"n_episodes": 3, "workers": 2}}
TRAINED = ("exp_1", "exp_2", "exp_3", "exp_1_literal")
EVALUATED = ("exp_1", "exp_2", "exp_3", "exp_4", "exp_5", "gen_1", "gen_2", "exp_1_literal",
             "exp_4_literal")
TRAIN = {f"train@{t}" for t in TRAINED}
EVALUATE = {f"evaluate@{e}" for e in EVALUATED}
STAGES = ("demos", "transforms", "features", "align", "models", "model_figures", "check",
          "augment", *sorted(TRAIN), *sorted(EVALUATE), "report")
POLICY_EVALUATIONS = {f"evaluate@{e}" for e in ("exp_1", "exp_2", "exp_3", "gen_1", "gen_2",
                                                 "exp_1_literal")}


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    env.pop("PYTHONPATH", None)
    env["DVC_NO_ANALYTICS"] = "1"
    for who in ("AUTHOR", "COMMITTER"):
        env[f"GIT_{who}_NAME"] = "pipeline test"
        env[f"GIT_{who}_EMAIL"] = "test@localhost"
    return env


def _run(cwd: Path, *cmd: str) -> str:
    proc = subprocess.run(cmd, cwd=cwd, env=_env(), capture_output=True, text=True)
    if proc.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} failed:\n{proc.stdout}\n{proc.stderr}")
    return proc.stdout + proc.stderr


def _ran(output: str) -> set[str]:
    return set(re.findall(r"Running stage '([^']+)'", output))


def _set_params(repo: Path, changes: dict) -> None:
    path = repo / "params.yaml"
    data = yaml.safe_load(path.read_text())
    for section, values in changes.items():
        data[section].update(values)
    path.write_text(yaml.safe_dump(data, sort_keys=False))


@pytest.fixture(scope="module")
def repo(tmp_path_factory) -> Path:
    """A git + DVC copy of this repository: tracked files, and untracked code and config.

    Untracked files under the artefact folders (data, models, reports) are outputs of
    the workspace's own runs and stay behind.
    """
    dest = tmp_path_factory.mktemp("pipeline") / "repo"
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


def test_repro_builds_everything_then_nothing(repo):
    out = _run(repo, "dvc", "repro")
    assert _ran(out) == set(STAGES)
    assert "Data and pipelines are up to date" in _run(repo, "dvc", "status")
    geo = pd.read_parquet(repo / "data" / "features" / "geometric.parquet")
    assert geo["demo"].nunique() == 3
    assert _ran(_run(repo, "dvc", "repro")) == set()


def test_param_changes_rerun_exactly_the_downstream_stages(repo):
    _run(repo, "dvc", "repro")
    _set_params(repo, {"transforms": {"smoothing_window_s": 0.2}})
    downstream = set(STAGES) - {"demos"}
    assert _ran(_run(repo, "dvc", "repro")) == downstream
    _set_params(repo, {"models": {"l_thre": 0.8}})
    # the naive EXP_3 set does not depend on the models: its dataset is unchanged, so
    # DVC does not retrain it (its evaluation shares the models params of the template)
    model_downstream = {"models", "model_figures", "check", "augment", "train@exp_1",
                        "train@exp_2", "train@exp_1_literal", *EVALUATE, "report"}
    assert _ran(_run(repo, "dvc", "repro")) == model_downstream
    _set_params(repo, {"train": {"max_epochs": 2}})
    assert _ran(_run(repo, "dvc", "repro")) == TRAIN | POLICY_EVALUATIONS | {"report"}
    _set_params(repo, {"eval": {"n_episodes": 4}})
    assert _ran(_run(repo, "dvc", "repro")) == EVALUATE | {"report"}
    table = json.loads((repo / "reports" / "success_table.json").read_text())
    assert set(table) == set(EVALUATED)
    assert all(m["n_episodes"] == 4 for m in table.values())
    assert (repo / "reports" / "report.md").read_text().count("| EXP_") >= 7
    _set_params(repo, {"demos": {"n_demos": 4}})
    status = _run(repo, "dvc", "status")
    assert "demos" in status
    assert _ran(_run(repo, "dvc", "repro")) == set(STAGES)
    geo = pd.read_parquet(repo / "data" / "features" / "geometric.parquet")
    assert geo["demo"].nunique() == 4
    assert _ran(_run(repo, "dvc", "repro")) == set()


def test_stage_commands_import_the_code_of_their_own_copy(repo):
    stage = repo / "src" / "peginhole" / "stages" / "demos.py"
    original = stage.read_text()
    stage.write_text(original + "\n(__import__('pathlib').Path('ran-copy-code')).touch()\n")
    try:
        _run(repo, "dvc", "repro", "demos")
        assert (repo / "ran-copy-code").exists()
    finally:
        stage.write_text(original)
        (repo / "ran-copy-code").unlink(missing_ok=True)


def test_exp_run_and_queue_run_their_own_code(repo):
    """``dvc exp run -S`` works, and a queued experiment runs the code it was queued with."""
    _run(repo, "dvc", "repro")
    out = _run(repo, "dvc", "exp", "run", "-S", "eval.n_episodes=2")
    assert "evaluate@exp_1" in out
    assert json.loads((repo / "reports" / "eval" / "exp_1.json").read_text())["n_episodes"] == 2
    report = repo / "src" / "peginhole" / "stages" / "report.py"
    original = report.read_text()
    marker = 'table["queued_code_marker"] = {"success_rate": 1.0}\n'
    report.write_text(original.replace("    with atomic_file(out / \"success_table.json\")",
                                       "    " + marker + "    with atomic_file(out / "
                                       "\"success_table.json\")"))
    assert "queued_code_marker" in report.read_text()
    _run(repo, "dvc", "exp", "run", "--queue", "-S", "eval.n_episodes=1")
    report.write_text(original)  # the workspace is back; the queued copy keeps the marker
    _run(repo, "dvc", "queue", "start")
    deadline = time.monotonic() + 900
    while time.monotonic() < deadline:
        status = _run(repo, "dvc", "queue", "status")
        if "Queued" not in status and "Running" not in status:
            break
        time.sleep(3)
    assert "Success" in status, status
    shown = _run(repo, "dvc", "exp", "show", "--json")
    assert "queued_code_marker" in shown
    workspace = json.loads((repo / "reports" / "success_table.json").read_text())
    assert "queued_code_marker" not in workspace
