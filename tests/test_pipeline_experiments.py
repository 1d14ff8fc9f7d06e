"""DVC experiments on the small pipeline, in a temporary copy of their own.

``dvc exp run -S`` retrains what a parameter reaches and ``dvc exp show`` reads it in a
terminal; a queued experiment runs the code it was queued with. A copy of its own of
the session's one build of the small pipeline (``test_pipeline.built_copy``): this
module runs last (``tests/conftest.py``), beside the rest of the suite, while
``tests/test_pipeline.py`` builds first on the other worker.
"""

from __future__ import annotations

import csv
import io
import json
import time
from pathlib import Path

import pytest
import yaml

from test_pipeline import _ran, _run, _run_columns, _stages, built_copy

pytestmark = pytest.mark.pipeline


def _commit_run(repo: Path) -> None:
    """Commit the workspace's run (lock, parameters, tracked outputs) as the baseline
    of the experiments that follow, as a user records one."""
    if _run(repo, "git", "status", "--porcelain").strip():
        _run(repo, "git", "add", "-A")
        _run(repo, "git", "commit", "-q", "-m", "baseline run")


@pytest.fixture(scope="module")
def repo(tmp_path_factory) -> Path:
    return built_copy(tmp_path_factory, "experiments")[0]


def test_dvc_views_fit_a_terminal(repo):
    """The metrics are numbers, few and small. With the run committed as the baseline (as a
    user records one), ``dvc exp run -S train.hidden_units=64`` reruns the training, what
    evaluates its policies and the report, and ``dvc exp show --only-changed`` in a
    200-column terminal shows the changed parameter with both its values and every metric
    that changed (on these params the policies never insert, so none does:
    tests/test_dvc_views.py has the default scale); ``--drop`` leaves parameters and
    metrics alone. The plots of the training and robustness curves are declared."""
    _run(repo, "dvc", "repro")
    metrics = json.loads((repo / "reports" / "metrics.json").read_text())
    assert set(metrics) == set(yaml.safe_load((repo / "params.yaml").read_text())
                               ["report"]["metrics"])
    assert all(isinstance(v, float) for v in metrics.values())
    _commit_run(repo)
    baseline = yaml.safe_load((repo / "params.yaml").read_text())["train"]["hidden_units"]
    out = _run(repo, "dvc", "exp", "run", "-S", "train.hidden_units=64")
    stages = _stages(repo)  # the training, the DAgger round on trained policies, what
    assert _ran(out) == {s for s in stages if s.startswith(  # evaluates them, the report
        ("train@", "train_contact@", "relabel_contact@", "train_dagger@",
         "evaluate_policy@"))} | {"robustness", "report"}
    policy = json.loads((repo / "models" / "policies" / "exp_1" / "seed_0" / "policy.json")
                        .read_text())
    assert policy["hidden_units"] == 64
    table = list(csv.DictReader(io.StringIO(
        _run_columns(repo, 200, "dvc", "exp", "show", "--only-changed", "--csv"))))
    workspace_and_commit = [r["train.hidden_units"] for r in table if r["typ"] == "baseline"]
    assert workspace_and_commit == ["64", str(baseline)]
    assert {r["train.hidden_units"] for r in table if r["typ"] != "baseline"} == {"64"}
    changed = set(table[0]) & set(metrics)
    for drop in ((), ("--drop", "data/|models/|reports/|src/")):
        shown = _run_columns(repo, 200, "dvc", "exp", "show", "--only-changed", "--no-pager",
                             *drop)
        print(shown)
        lines = shown.splitlines()
        assert max(len(line) for line in lines) <= 200, shown
        header = next(line for line in lines if "Experiment" in line).split()
        assert {"train.hidden_units", *changed} <= set(header), shown
    listed = _run(repo, "dvc", "plots", "show", "--json")
    assert "reports/train/exp_1/seed_0.csv" in listed
    assert "reports/robustness/errors.hole_lateral_m/exp_1.csv" in listed
    _run(repo, "git", "checkout", "--", ".")  # back to the baseline run: its params and
    _run(repo, "dvc", "checkout")              # files, and its outputs from the cache
    assert "Data and pipelines are up to date" in _run(repo, "dvc", "status")


def test_queued_experiments_run_their_own_code(repo):
    """A queued experiment runs the code it was queued with, not the workspace's, and
    reruns only what the queued change touches (a note of the report: the report)."""
    _run(repo, "dvc", "repro")
    _commit_run(repo)
    report = repo / "src" / "peginhole" / "stages" / "report.py"
    original = report.read_text()
    anchor = '    with atomic_file(out / "metrics.json") as tmp:'
    assert anchor in original
    marker = '    metrics["queued_code_marker"] = 1.0\n'
    report.write_text(original.replace(anchor, marker + anchor))
    # a note of the report: the queued copy reruns the report stage and nothing else
    _run(repo, "dvc", "exp", "run", "--queue", "-S", "report.notes.gen_1=queued")
    report.write_text(original)  # the workspace is back; the queued copy keeps the marker
    _run(repo, "dvc", "queue", "start")
    deadline = time.monotonic() + 900
    while time.monotonic() < deadline:
        status = _run(repo, "dvc", "queue", "status")
        if "Queued" not in status and "Running" not in status:
            break
        time.sleep(3)
    assert "Success" in status, status
    names = [line.split()[1] for line in status.splitlines() if "Success" in line]
    assert len(names) == 1, status
    assert _ran(_run(repo, "dvc", "queue", "logs", names[0])) == {"report"}
    shown = _run(repo, "dvc", "exp", "show", "--json")
    assert "queued_code_marker" in shown
    workspace = json.loads((repo / "reports" / "metrics.json").read_text())
    assert "queued_code_marker" not in workspace
