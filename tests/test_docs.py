"""The documentation does not drift from the code: every key of params.yaml is in
docs/parameters.md with its default, links between the project's pages resolve, and
nothing points at material outside the project."""

from __future__ import annotations

import re

import pytest
import yaml

from conftest import REPO

TABLES = ("readings", "datasets", "contact_datasets", "dagger_datasets", "experiments", "report")


def _parameter_rows() -> dict[str, dict[str, str]]:
    """``{section: {key: default cell}}`` from the tables of docs/parameters.md."""
    rows: dict[str, dict[str, str]] = {}
    section = None
    for line in (REPO / "docs" / "parameters.md").read_text().splitlines():
        if line.startswith("## "):
            heading = re.match(r"^## `?(\w+)`?\s*$", line)
            section = heading.group(1) if heading else None
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if section and line.startswith("| `") and len(cells) >= 3:
            rows.setdefault(section, {})[cells[0].strip("`")] = cells[2]
    return rows


def _default_text(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    if isinstance(value, list):
        return "[" + ", ".join(_default_text(v) for v in value) + "]"
    return str(value)


def _same(cell: str, value) -> bool:
    shown = cell.split("`")[1] if "`" in cell else cell
    try:
        return yaml.safe_load(shown) == value
    except yaml.YAMLError:
        return shown == _default_text(value)


def test_every_parameter_is_documented_with_its_default():
    params = yaml.safe_load((REPO / "params.yaml").read_text())
    rows = _parameter_rows()
    missing, wrong = [], []
    for section, values in params.items():
        if section in TABLES:
            continue
        flat = {}
        for key, value in values.items():  # a mapping of keys, e.g. robustness.factors
            flat.update({f"{key}.{k}": v for k, v in value.items()} if isinstance(value, dict)
                        else {key: value})
        for key, value in flat.items():
            cell = rows.get(section, {}).get(key)
            if cell is None:
                missing.append(f"{section}.{key}")
            elif not _same(cell, value):
                wrong.append(f"{section}.{key}: docs {cell!r}, params.yaml {value!r}")
    assert missing == []
    assert wrong == []
    stale = [f"{s}.{k}" for s, keys in rows.items() if s in params for k in keys
             if k not in params[s] and k.split(".")[0] not in params[s]]
    assert stale == []


PAGES = [*sorted((REPO / "docs").glob("*.md")), REPO / "README.md"]


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_links_resolve_and_nothing_points_outside_the_project(page):
    text = page.read_text()
    assert "shared/" not in text
    assert "SPEC" not in text
    for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text):
        if target.startswith(("http://", "https://")):
            continue
        assert (page.parent / target).exists(), f"{page.name}: broken link {target}"
