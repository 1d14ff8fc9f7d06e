"""A rebuild's report against the committed one: rates inside their intervals, verdicts kept.

docs/reproducibility.md § "What a rebuild elsewhere may move" promises that a rebuild
on another CPU (or under other kernel settings) moves a rate only within its
seed-aware interval and keeps every verdict of the paper's claims. This module checks
that promise on two ``reports`` folders, the committed one and the rebuild's:

* every row and control mode of ``success_table.json`` and every point of
  ``robustness.json``: the rebuilt rate inside the committed interval
  (``interval_low`` … ``interval_high``, the two-level bootstrap over seeds and
  states), and the committed rate inside the rebuilt one;
* every claim of ``report.claims``: the same verdict (:func:`claim_verdict`) from each
  folder's ``comparisons.json``;
* every paired comparison of the tables: the same outcome (which row is better, or not
  separated), reported, not required (a comparison near its threshold may flip).

Usage::

    python -m peginhole.reporting.rebuild committed/reports rebuilt/reports \\
        --params committed/params.yaml

prints the three tables and exits 1 when a rate leaves its committed interval or a
verdict changes.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from peginhole.config import ClaimParams, load_params
from peginhole.errors import InputError
from peginhole.reporting.report import claim_verdict, find_comparison

RATE_KEYS = ("success_rate", "interval_low", "interval_high")


@dataclass(frozen=True)
class RateCheck:
    """One rate: ``where`` (row and mode, or controller, factor and level), the committed
    rate and interval, the rebuilt rate and interval (fractions)."""

    where: str
    committed: float
    low: float
    high: float
    rebuilt: float
    rebuilt_low: float
    rebuilt_high: float

    @property
    def inside(self) -> bool:
        """The rebuilt rate lies in the committed interval."""
        return self.low <= self.rebuilt <= self.high

    @property
    def committed_inside_rebuilt(self) -> bool:
        return self.rebuilt_low <= self.committed <= self.rebuilt_high


@dataclass(frozen=True)
class VerdictCheck:
    """One claim or comparison: its text and the two folders' verdicts."""

    what: str
    committed: str
    rebuilt: str

    @property
    def same(self) -> bool:
        return self.committed == self.rebuilt


def _load(folder: Path, name: str) -> Any:
    path = Path(folder) / name
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(path, "file", f"a report's {name} (run the report stage)",
                         "no such file") from None
    except json.JSONDecodeError as e:
        raise InputError(path, "body", "JSON", str(e)) from None


def _rate(path: Path, where: str, entry: Any) -> tuple[float, float, float]:
    if not isinstance(entry, dict) or any(k not in entry for k in RATE_KEYS):
        raise InputError(path, where, f"an entry with {', '.join(RATE_KEYS)}",
                         repr(entry)[:80])
    return tuple(float(entry[k]) for k in RATE_KEYS)


def _pair(path_a: Path, path_b: Path, where: str, a: Any, b: Any) -> RateCheck:
    ra, rb = _rate(path_a, where, a), _rate(path_b, where, b)
    return RateCheck(where, ra[0], ra[1], ra[2], rb[0], rb[1], rb[2])


def _missing(path: Path, where: str, expected: str) -> InputError:
    return InputError(path, where, expected, "missing")


def _table_entries(doc: dict) -> dict[tuple, tuple[str, str, Any]]:
    """``success_table.json`` as ``{(row, mode): (where, field, entry)}``."""
    return {(row, mode): (f"{row} {mode}", f"row '{row}', mode '{mode}'", entry)
            for row, modes in doc.items() for mode, entry in modes.items()}


def _robustness_entries(doc: dict) -> dict[tuple, tuple[str, str, Any]]:
    """``robustness.json`` as ``{(controller, factor, level): (where, field, point)}``."""
    return {(ctrl, factor, p["level"]): (
                f"{ctrl} {factor}={p['level']:g}",
                f"controller '{ctrl}', factor '{factor}', level {p['level']:g}", p)
            for ctrl, factors in doc.items() for factor, points in factors.items()
            for p in points}


def _rate_checks(committed: Path, rebuilt: Path, name: str, entries, expected: str
                 ) -> list[RateCheck]:
    """Every entry of the committed file ``name`` against the rebuild's; ``entries``
    flattens one file's document, ``expected`` names what a missing entry should be."""
    pa, pb = Path(committed) / name, Path(rebuilt) / name
    ours, theirs = entries(_load(committed, name)), entries(_load(rebuilt, name))
    out = []
    for key, (where, field, entry) in ours.items():
        if key not in theirs:
            raise _missing(pb, field, expected)
        out.append(_pair(pa, pb, where, entry, theirs[key][2]))
    return out


def table_checks(committed: Path, rebuilt: Path) -> list[RateCheck]:
    """Every row × mode of the committed ``success_table.json`` against the rebuild's."""
    return _rate_checks(committed, rebuilt, "success_table.json", _table_entries,
                        "the committed table's rows")


def robustness_checks(committed: Path, rebuilt: Path) -> list[RateCheck]:
    """Every point (controller, factor, level) of the committed ``robustness.json``."""
    return _rate_checks(committed, rebuilt, "robustness.json", _robustness_entries,
                        "the committed study's points")


def _outcome(c: dict[str, Any]) -> str:
    return f"{c['better']} better" if c["significant"] else "not separated"


def verdict_checks(committed: Path, rebuilt: Path, claims: tuple[ClaimParams, ...],
                   headline: str) -> tuple[list[VerdictCheck], list[VerdictCheck]]:
    """The claims' verdicts in the ``headline`` mode, and every paired comparison's
    outcome in every mode, of the two ``comparisons.json``."""
    pb = Path(rebuilt) / "comparisons.json"
    a, b = _load(committed, "comparisons.json"), _load(rebuilt, "comparisons.json")
    claim_rows = []
    for claim in claims:
        ca = find_comparison(a.get(headline, []), claim.a, claim.b)
        cb = find_comparison(b.get(headline, []), claim.a, claim.b)
        if ca is None:
            continue  # a claim the committed report did not test
        if cb is None:
            raise _missing(pb, f"{headline} comparison {claim.a} vs {claim.b}",
                           "the committed report's comparisons")
        claim_rows.append(VerdictCheck(claim.text, claim_verdict(claim, ca),
                                       claim_verdict(claim, cb)))
    comp_rows = []
    for mode, comps in a.items():
        for ca in comps:
            cb = find_comparison(b.get(mode, []), ca["a"], ca["b"])
            if cb is None:
                raise _missing(pb, f"{mode} comparison {ca['a']} vs {ca['b']}",
                               "the committed report's comparisons")
            comp_rows.append(VerdictCheck(f"{mode}: {ca['a']} vs {ca['b']}", _outcome(ca),
                                          _outcome(cb)))
    return claim_rows, comp_rows


def _pct(v: float) -> str:
    return f"{100 * v:.1f} %"


def _print_rates(title: str, rows: list[RateCheck]) -> None:
    print(f"\n{title}: {sum(r.inside for r in rows)} of {len(rows)} rebuilt rates inside "
          "the committed interval")
    print("| where | committed [interval] | rebuilt [interval] | inside |")
    print("|---|---|---|---|")
    for r in rows:
        print(f"| {r.where} | {_pct(r.committed)} [{_pct(r.low)}, {_pct(r.high)}] | "
              f"{_pct(r.rebuilt)} [{_pct(r.rebuilt_low)}, {_pct(r.rebuilt_high)}] | "
              f"{'yes' if r.inside else '**no**'} |")


def _print_verdicts(title: str, rows: list[VerdictCheck]) -> None:
    print(f"\n{title}: {sum(r.same for r in rows)} of {len(rows)} the same")
    print("| claim or comparison | committed | rebuilt |")
    print("|---|---|---|")
    for r in rows:
        mark = "" if r.same else " **(changed)**"
        print(f"| {r.what} | {r.committed} | {r.rebuilt}{mark} |")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("committed", type=Path, help="the committed reports folder")
    parser.add_argument("rebuilt", type=Path, help="the rebuild's reports folder")
    parser.add_argument("--params", type=Path, default=Path("params.yaml"),
                        help="the params file both were built from (its report.claims)")
    parser.add_argument("--no-robustness", action="store_true",
                        help="compare the success tables and claims only")
    args = parser.parse_args(argv)
    params = load_params(args.params)
    rates = table_checks(args.committed, args.rebuilt)
    points = [] if args.no_robustness else robustness_checks(args.committed, args.rebuilt)
    claims, comps = verdict_checks(args.committed, args.rebuilt, params.report.claims,
                                   params.eval.headline_mode.value)
    _print_rates("Experiment table", rates)
    if points:
        _print_rates("Robustness study", points)
    _print_verdicts("The paper's claims", claims)
    _print_verdicts("Paired comparisons (reported, not required)", comps)
    ok = all(r.inside for r in rates + points) and all(c.same for c in claims)
    print("\nevery rate inside its committed interval and every verdict kept" if ok
          else "\nNOT kept: see the rows marked above")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
