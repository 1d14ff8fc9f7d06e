"""Shared fixtures: parameters and synthetic raw folders built with the real stages."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from peginhole.config import Params, params_from_dict
from peginhole.stages.demos import run_demos

REPO = Path(__file__).resolve().parents[1]


def small_params(**sections: dict) -> Params:
    """Default params with short demonstrations; ``sections`` override keys."""
    data: dict = {"demos": {"n_demos": 3, "duration_min_s": 2.0, "duration_max_s": 3.0}}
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
    """``params`` with keys of one section replaced (validated again)."""
    return dataclasses.replace(params, **{section: dataclasses.replace(
        getattr(params, section), **values)})


def leftovers(folder: Path) -> list[str]:
    """Names of everything in ``folder`` (empty when it does not exist)."""
    return sorted(p.name for p in folder.iterdir()) if folder.exists() else []
