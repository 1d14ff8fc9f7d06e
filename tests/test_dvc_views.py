"""``dvc exp show --only-changed`` at the default scale, on a stand-in of the pipeline.

The small params of ``tests/test_pipeline.py`` train policies that never insert, so a
change of the network's width moves no metric there. This stand-in has what a width
change moves at the default scale: one policy folder per BC dataset of ``params.yaml``
(the dependency columns) and, per experiment of ``report.metrics``, a rate with four
digits that differs between the two runs (the metric columns). Its stages only write
files, so DVC renders the table the pipeline's runs would give, in seconds.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from peginhole.config import load_params
from test_pipeline import _ran, _run, _run_columns

from conftest import REPO

pytestmark = pytest.mark.pipeline

TRAIN = """\
import sys
from pathlib import Path
import yaml
width = yaml.safe_load(open("params.yaml"))["train"]["hidden_units"]
folder = Path("models/policies") / sys.argv[1]
folder.mkdir(parents=True, exist_ok=True)
(folder / "weights.txt").write_text(f"{sys.argv[1]} {width}")
"""

REPORT = """\
import hashlib, json, sys
from pathlib import Path
weights = "".join(p.read_text() for p in sorted(Path("models/policies").glob("*/weights.txt")))
def rate(name):
    digest = hashlib.sha256((name + weights).encode()).hexdigest()
    return round(0.5 + int(digest[:8], 16) / 16**8 / 2.001, 4)
Path("reports").mkdir(exist_ok=True)
Path("reports/metrics.json").write_text(json.dumps({n: rate(n) for n in sys.argv[1:]}))
"""


def _stand_in(root: Path, datasets: list[str], metrics: list[str]) -> Path:
    """A git + DVC project: ``train@<dataset>`` writes a policy folder that depends on
    ``train.hidden_units``; ``report`` reads them all and writes one rate per metric."""
    repo = root / "stand_in"
    repo.mkdir()
    (repo / "train.py").write_text(TRAIN)
    (repo / "report.py").write_text(REPORT)
    (repo / "params.yaml").write_text(yaml.safe_dump({"train": {"hidden_units": 100}}))
    folders = [f"models/policies/{d}" for d in datasets]
    stages = {"train": {"foreach": datasets, "do": {
                  "cmd": "python train.py ${item}", "deps": ["train.py"],
                  "params": ["train.hidden_units"], "outs": ["models/policies/${item}"]}},
              "report": {"cmd": "python report.py " + " ".join(metrics),
                         "deps": ["report.py", *folders],
                         "metrics": [{"reports/metrics.json": {"cache": False}}]}}
    (repo / "dvc.yaml").write_text(yaml.safe_dump({"stages": stages}, sort_keys=False))
    for cmd in (("git", "init", "-q"), ("dvc", "init", "-q"), ("dvc", "repro"),
                ("git", "add", "-A"), ("git", "commit", "-q", "-m", "baseline run")):
        _run(repo, *cmd)
    return repo


def _shown_header(repo: Path) -> tuple[list[str], int]:
    """The header cells of ``dvc exp show --only-changed`` in a 200-column terminal,
    and the widest line."""
    shown = _run_columns(repo, 200, "dvc", "exp", "show", "--only-changed", "--no-pager")
    print(shown)
    lines = shown.splitlines()
    header = next(line for line in lines if "Experiment" in line)
    return header.split(), max(len(line) for line in lines)


def _policy_datasets() -> list[str]:
    params = load_params(REPO / "params.yaml")
    return [*params.datasets, *params.wrench_datasets]


def test_a_width_change_at_the_default_scale_fits_200_columns(tmp_path):
    """Every metric of ``report.metrics`` changes, every policy folder changes: the
    changed parameter and every metric stay readable; the dependency hashes after the
    first collapse to ``…`` (DVC's rule: the first column of each group stays)."""
    metrics = list(load_params(REPO / "params.yaml").report.metrics)
    assert metrics
    repo = _stand_in(tmp_path, _policy_datasets(), metrics)
    out = _run(repo, "dvc", "exp", "run", "-S", "train.hidden_units=64")
    assert _ran(out) == {f"train@{d}" for d in _policy_datasets()} | {"report"}
    header, width = _shown_header(repo)
    assert width <= 200
    assert {"train.hidden_units", *metrics} <= set(header)


def test_every_experiments_rate_as_a_metric_would_not_fit(tmp_path):
    """The negative case, the reason ``report.metrics`` is a short list: with every
    experiment's rate a metric, DVC collapses some of them to ``…``."""
    every = list(load_params(REPO / "params.yaml").experiments.names())
    repo = _stand_in(tmp_path, _policy_datasets(), every)
    _run(repo, "dvc", "exp", "run", "-S", "train.hidden_units=64")
    header, width = _shown_header(repo)
    assert width <= 200  # DVC fits the table to the terminal ...
    assert not set(every) <= set(header)  # ... by hiding metrics


def test_the_stand_in_rates_differ_between_the_runs(tmp_path):
    """The stand-in is a fair test: its rates change with the width (no metric column
    can drop out of ``--only-changed`` for being equal in both runs)."""
    metrics = list(load_params(REPO / "params.yaml").report.metrics)
    repo = _stand_in(tmp_path, _policy_datasets()[:2], metrics)
    before = json.loads((repo / "reports" / "metrics.json").read_text())
    _run(repo, "dvc", "exp", "run", "-S", "train.hidden_units=64")
    after = json.loads((repo / "reports" / "metrics.json").read_text())
    assert set(before) == set(after) == set(metrics)
    assert all(before[k] != after[k] for k in metrics)
