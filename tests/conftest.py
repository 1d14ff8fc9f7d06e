"""Shared fixtures: parameters and synthetic raw folders built with the real stages."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from peginhole.config import Params, params_from_dict, params_to_dict
from peginhole.stages.demos import run_demos

REPO = Path(__file__).resolve().parents[1]
REPO_PARAMS = yaml.safe_load((REPO / "params.yaml").read_text())


PIPELINE_FIRST, PIPELINE_LAST = "test_pipeline.py", "test_pipeline_experiments.py"


def pytest_collection_modifyitems(config, items) -> None:
    """Run the DVC pipeline module first and the one that copies its build last.

    ``tests/test_pipeline.py`` builds the small pipeline once for the session; with
    ``scripts/test.sh``'s two workers (whole files each, in this order:
    ``--no-loadscope-reorder``) the other worker runs the rest of the suite meanwhile,
    and ``tests/test_pipeline_experiments.py`` copies the finished build instead of
    building its own.
    """
    rank = {PIPELINE_FIRST: 0, PIPELINE_LAST: 2}
    items.sort(key=lambda item: rank.get(item.path.name, 1))  # stable: file order kept


def repo_params_dict() -> dict:
    """A fresh copy of the repository's params.yaml as plain data."""
    return copy.deepcopy(REPO_PARAMS)


def small_params(**sections: dict) -> Params:
    """The repository's params with short demonstrations; ``sections`` override keys."""
    data = repo_params_dict()
    data["demos"].update(n_demos=3, duration_min_s=2.0, duration_max_s=3.0)
    for name, values in sections.items():
        data.setdefault(name, {}).update(values)
    return params_from_dict(data)


@pytest.fixture
def params() -> Params:
    return small_params()


@pytest.fixture
def raw_dir(tmp_path: Path, params: Params) -> Path:
    """A raw folder with three synthetic demonstrations."""
    out = tmp_path / "raw"
    run_demos(params, out)
    return out


def replace(params: Params, section: str, **values) -> Params:
    """``params`` with keys of one section replaced (converted and validated again)."""
    data = params_to_dict(params)
    data[section].update(values)
    return params_from_dict(data)


def leftovers(folder: Path) -> list[str]:
    """Names of everything in ``folder`` (empty when it does not exist)."""
    return sorted(p.name for p in folder.iterdir()) if folder.exists() else []
