"""The typer CLI: help for every stage, one-line errors with exit status 2."""

from __future__ import annotations

import subprocess
import sys

import pytest
from typer.testing import CliRunner

from peginhole.cli import app

from conftest import REPO

STAGES = {
    "demos": ["--out", "--params"],
    "transforms": ["--raw", "--out", "--params"],
    "features": ["--poses", "--out"],
    "align": ["--features", "--out", "--params"],
    "models": ["--aligned", "--out", "--params"],
    "model-figures": ["--aligned", "--models", "--out", "--params"],
    "check": ["--features", "--out", "--reading", "--params"],
    "augment": ["--models", "--poses", "--features", "--out", "--params"],
    "train": ["--dataset", "--out", "--params"],
    "evaluate": ["--name", "--controller", "--source", "--representation", "--diameter",
                 "--reading", "--out", "--metrics", "--params"],
    "report": ["--metrics", "--evaluations", "--figures", "--out", "--params"],
}


def test_top_level_help_lists_every_stage():
    result = CliRunner().invoke(app, ["--help"])
    assert result.exit_code == 0
    for stage in STAGES:
        assert stage in result.output


@pytest.mark.parametrize("stage", STAGES)
def test_stage_help_describes_every_option(stage):
    result = CliRunner().invoke(app, [stage, "--help"], terminal_width=200)
    assert result.exit_code == 0
    assert f"Stage {stage.replace('-', '_')}" in result.output
    for option in STAGES[stage]:
        assert option in result.output


def test_user_error_is_one_line_without_traceback(tmp_path):
    params = tmp_path / "params.yaml"
    params.write_text("demos:\n  n_demos: 1\n")
    result = CliRunner().invoke(app, ["demos", "--params", str(params),
                                      "--out", str(tmp_path / "raw")])
    assert result.exit_code == 2
    assert "Traceback" not in result.output
    assert "demos.n_demos: expected an integer in [2, 10000]" in result.output
    assert not (tmp_path / "raw").exists()


def test_bad_option_value_is_one_line(tmp_path):
    result = CliRunner().invoke(app, ["check", "--reading", "paper"])
    assert result.exit_code == 2
    assert "--reading: value: expected default, literal or both, found 'paper'" in result.output


def test_console_entry_point_runs_as_module():
    out = subprocess.run([sys.executable, "-m", "peginhole", "--help"], cwd=REPO,
                         capture_output=True, text=True, check=True)
    assert "transforms" in out.stdout
