"""Draw the README's figure: the quarter-car study's Pareto projection with the reference and the chosen design.

    python docs/readme_figure.py [--out docs/images/readme_pareto.png]

Runs the README's ten-line study (the built-in ``quarter_car`` model, 64 + 16
Sobol runs, 2·10^4 candidates, 12 verified, seed 1) in a temporary folder and
saves :func:`chassisopt.report.static.pareto_plot` on its two most conflicting
objectives.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from chassisopt import Study
from chassisopt.report import open_study, query, static
from chassisopt.templates import study_template

HERE = Path(__file__).resolve().parent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=HERE / "images" / "readme_pareto.png")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "qc"
        folder.mkdir()
        (folder / "study.toml").write_text(study_template(
            "quarter_car", n=64, validation=16, candidates=20_000, verify=12, executor="serial", infill=0,
            method="sample"))
        Study.open(folder).run(until="decide")
        with open_study(folder) as r:
            a, b = query.objective_pairs(r)[0]
            fig = static.pareto_plot(r, a, b)
        args.out.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(args.out, dpi=100)
    print(args.out)


if __name__ == "__main__":
    main()
