"""Print the reference car's ride indexes, every running condition, as a markdown table.

The table of ``docs/full_car_changes.md`` is regenerated with::

    python scripts/reference_indexes.py > table.md

Each condition is simulated once for the reference design of the full-car ride model
(:class:`chassisopt.vehicle.full_car.FullCarRide`, default parameters). With
``--before FILE`` (a table this script printed earlier, e.g. on an older version),
the table gets that value and the change in per cent beside each index present in both.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from chassisopt.vehicle.full_car import FullCarRide


def reference_indexes(model: FullCarRide | None = None) -> list[tuple[str, str, float, str]]:
    """(full index name, unit, value at the reference design, status) of every condition."""
    model = model or FullCarRide()
    X = model.space.reference
    rows = []
    for cond in model.conditions:
        ev = model.evaluate(X, condition=cond.name)
        for j, (full, index) in enumerate(zip(cond.index_names, cond.indexes)):
            rows.append((full, index.unit, float(ev.Y[0, j]), str(ev.status[0])))
    return rows


def read_table(path: Path) -> dict[str, float]:
    """Index values of a table this script printed: the first value column by full index name."""
    out = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 3 and cells[0].startswith("`"):
            try:
                out[cells[0].strip("`")] = float(cells[2])
            except ValueError:
                continue
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", type=Path, help="an earlier table of this script to compare with")
    args = parser.parse_args(argv)
    before = read_table(args.before) if args.before else {}
    rows = reference_indexes()
    if before:
        print("| index | unit | before | after | change |")
        print("|---|---|---|---|---|")
    else:
        print("| index | unit | value |")
        print("|---|---|---|")
    for full, unit, value, status in rows:
        shown = f"{value:.4g}" if status == "ok" else f"{status}"
        if before:
            old = before.get(full)
            if old is None:
                print(f"| `{full}` | {unit} | (new) | {shown} | |")
            else:
                change = f"{100.0 * (value - old) / old:+.1f} %" if old else ""
                print(f"| `{full}` | {unit} | {old:.4g} | {shown} | {change} |")
        else:
            print(f"| `{full}` | {unit} | {shown} |")
    if before:
        gone = [name for name in before if name not in {r[0] for r in rows}]
        for name in gone:
            print(f"| `{name}` | | {before[name]:.4g} | (removed) | |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
