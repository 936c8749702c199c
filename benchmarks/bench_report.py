"""Report generation for a study with 10^6 candidates and a front of more than 10^4 designs.

The study: DTLZ2 (4 variables, 3 objectives; a built-in known-answer model, so the exact runs take
no time), 128 + 32 exact runs, quadratic surrogates, 10^6 Sobol candidates, 200 verified designs.
Its front holds about 2·10^4 designs. The stages run first (not timed); then the report is written
three times:

* ``write_report`` as ``chassisopt report`` does it: the HTML page, the PNG and PDF figures, the
  tables as CSV and Parquet, chosen.toml;
* the HTML page alone (``report_html``);
* the reference: the same plotly figures each written as its own page by ``Figure.write_html``
  (plotly's default, plotly.js embedded in every file).

It prints the times, the sizes, and checks that the page holds every design of the front and
every verified design (the candidate cloud alone is decimated). When Debian's chromium and
playwright are installed it also times opening the page in headless Chromium.

Run:  python benchmarks/bench_report.py  [--candidates 1000000] [--keep FOLDER]
Targets (issue): <= 60 s and an HTML file <= 25 MB.
"""

from __future__ import annotations

import argparse
import re
import shutil
import tempfile
import time
from pathlib import Path

STUDY = """
[study]
name = "bench-report"
model = "dtlz2"
seed = 1

[model.parameters]
n_vars = 4

[doe]
n = 128
validation = 32

[run]
executor = "serial"

[fit]
kinds = ["quadratic"]
folds = 0

[search]
n = {candidates}

[verify]
max_designs = 200
"""


def _open_in_chromium(page: Path) -> float | None:
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        return None
    if not Path("/usr/bin/chromium").exists():
        return None
    with sync_playwright() as p, tempfile.TemporaryDirectory() as profile:
        browser = p.chromium.launch_persistent_context(
            profile, executable_path="/usr/bin/chromium", headless=True,
            args=["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync"])
        try:
            tab = browser.new_page()
            start = time.perf_counter()
            tab.goto(page.as_uri(), wait_until="load")
            tab.wait_for_function("document.querySelectorAll('div.figure .js-plotly-plot').length === "
                                  "document.querySelectorAll('div.figure').length")
            return time.perf_counter() - start
        finally:
            browser.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--candidates", type=int, default=1_000_000)
    parser.add_argument("--keep", type=Path, default=None, help="write the study here and keep it")
    args = parser.parse_args()

    from chassisopt import Study
    from chassisopt.report import figures, query, write_report
    from chassisopt.report.html import report_html

    folder = args.keep or Path(tempfile.mkdtemp(prefix="bench-report-"))
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "study.toml").write_text(STUDY.format(candidates=args.candidates))
    study = Study.open(folder)
    start = time.perf_counter()
    study.run(until="decide")
    stages_s = time.perf_counter() - start
    with study.store(readonly=True) as store:
        search = store.stage("search")[1]
        n_verified = store.stage("verify")[1]["n_verified"]
    print(f"study: {search['n_candidates']:,} candidates, {search['n_front']:,} on the front, {n_verified} verified "
          f"(stages {stages_s:.1f} s, not part of the report time)")

    start = time.perf_counter()
    written = write_report(study)
    full_s = time.perf_counter() - start
    size = written.html.stat().st_size
    print(f"write_report (page + PNG/PDF figures + CSV/Parquet tables + chosen.toml): {full_s:.1f} s, "
          f"{len(written.files)} files; report.html {size / 1e6:.1f} MB")

    with query.open_study(folder) as r:
        start = time.perf_counter()
        text, names, _ = report_html(r)
        page_s = time.perf_counter() - start
        # the reference: every figure as its own page, plotly's default (plotly.js in each file)
        ref_dir = Path(tempfile.mkdtemp(prefix="bench-report-ref-"))
        start = time.perf_counter()
        pairs = query.objective_pairs(r)
        figs = [figures.coverage_figure(r), figures.correlation_figure(r), figures.parity_figure(r),
                *[figures.pareto_figure(r, a, b, cloud_points=r.study.spec.report.cloud) for a, b in pairs],
                figures.parallel_figure(r), figures.robustness_figure(r), figures.verification_figure(r),
                figures.improvement_figure(r)]
        for i, fig in enumerate(f for f in figs if f is not None):
            fig.write_html(ref_dir / f"figure_{i}.html", include_plotlyjs=True)
        ref_s = time.perf_counter() - start
        ref_size = sum(p.stat().st_size for p in ref_dir.iterdir())
        shutil.rmtree(ref_dir)
        n_front = len(query.front(r))
    print(f"report_html alone: {page_s:.1f} s, {len(text) / 1e6:.1f} MB, {len(names)} figures")
    print(f"reference, one page per figure (Figure.write_html): {ref_s:.1f} s, {ref_size / 1e6:.1f} MB in all "
          f"-> one page is {ref_size / size:.1f}x smaller")
    # the front is never decimated: its count is in every projection's legend
    shown = {int(m.replace(",", "")) for m in re.findall(r"surrogate Pareto set \(([\d,]+)\)", text)}
    verified_shown = sorted({int(m) for m in re.findall(r"verified, exact \((\d+)\)", text)})
    print(f"front designs in each projection: {sorted(shown)} (front {n_front:,}); "
          f"verified designs in each projection: {verified_shown} of {n_verified}")
    assert shown == {n_front}, "the front must not be decimated"
    load_s = _open_in_chromium(written.html)
    if load_s is not None:
        print(f"opened in headless Chromium, every figure drawn: {load_s:.1f} s")
    ok = full_s <= 60 and size <= 25e6
    print(f"targets (<= 60 s, <= 25 MB): {'met' if ok else 'NOT met'}")
    if args.keep is None:
        shutil.rmtree(folder)


if __name__ == "__main__":
    main()
