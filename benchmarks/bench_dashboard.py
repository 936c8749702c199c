"""Dashboard interactions on a 10^6-candidate study: each one's answer time, through the server.

Every interaction is sent as the browser sends it (``POST /_dash-update-component``, with
the token) to the guarded app in this process, so the time includes the callback, the
query layer and the JSON the page receives. Each is repeated and the median printed, next to
the reference it replaces: recounting the thresholds by predicting the 10^6 candidates
again (what the dashboard does once, at start, in the background).

Usage::

    python benchmarks/bench_dashboard.py STUDY      # a finished study with 10^6 candidates

Without STUDY it writes ``bench-dashboard-study/`` from ``examples/quarter_car.toml`` (10^6
candidates, two travel constraints, quadratic surrogates) and runs it first (minutes).
"""

from __future__ import annotations

import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from chassisopt import Study
from chassisopt.dashboard import build
from chassisopt.dashboard import app as A
from chassisopt.report import query as q

ROOT = Path(__file__).resolve().parent.parent
BASE = "http://127.0.0.1:8050"
TOKEN = "bench-" + "b" * 40
REPEATS = 5


def _study() -> Path:
    if len(sys.argv) > 1:
        return Path(sys.argv[1])
    folder = ROOT / "bench-dashboard-study"
    file = folder / "study.toml"
    if not file.exists():
        folder.mkdir(exist_ok=True)
        text = (ROOT / "examples" / "quarter_car.toml").read_text()
        text = text.replace('# "rough_60.travel_max" = { max = 0.1 }',
                            '"pothole_40.travel_max" = { max = 0.045 }\n"rough_60.travel_max" = { max = 0.047 }')
        # quadratic surrogates: the search (and the dashboard's start-up pass) in minutes, not an hour
        text = text.replace('kinds = ["linear", "quadratic", "kriging", "neural"]', 'kinds = ["quadratic"]')
        text = text.replace("folds = 5", "folds = 0").replace('[fit.params.kriging]\nhyperparameters = "per_output"', "")
        file.write_text(text)
    print(f"running {file} up to decide (once)")
    Study.open(file).run(until="decide")
    return file


class Page:
    """Sends callbacks as the page does, through the token guard."""

    def __init__(self, board) -> None:
        self.client = board.wsgi.test_client()
        self.map = board.dash.callback_map
        self.headers = {"Authorization": f"token {TOKEN}"}

    def call(self, output: str, values: dict, changed: str) -> tuple[float, dict]:
        """Send one callback; *values* maps ``id.property`` (or ``pattern-type.property`` for ALL) to values."""
        spec = self.map[output]

        def item(dep):
            key = dep["id"]
            if key.startswith("{"):
                kind = json.loads(key)["type"]
                return [{"id": {"type": kind, "index": name}, "property": dep["property"], "value": v}
                        for name, v in values[f"{kind}.{dep['property']}"]]
            return {"id": key, "property": dep["property"], "value": values.get(f"{key}.{dep['property']}")}

        outs = [{"id": o.split(".")[0], "property": o.split(".")[1]} for o in output.strip(".").split("...")]
        body = {"output": output, "outputs": outs if len(outs) > 1 else outs[0],
                "inputs": [item(d) for d in spec["inputs"]], "state": [item(d) for d in spec["state"]],
                "changedPropIds": [changed]}
        start = time.perf_counter()
        r = self.client.post("/_dash-update-component", data=json.dumps(body), content_type="application/json",
                             base_url=BASE, headers=self.headers)
        seconds = time.perf_counter() - start
        if r.status_code not in (200, 204):
            raise RuntimeError(f"{output}: HTTP {r.status_code}: {r.data[:300]!r}")
        return seconds, (r.get_json() if r.status_code == 200 else {})


def _median(fn) -> float:
    return statistics.median(fn() for _ in range(REPEATS))


def main() -> None:
    file = _study()
    t0 = time.perf_counter()
    board = build(file, token=TOKEN)
    state = board.state
    c = state.candidates(wait=True)
    t_candidates = time.perf_counter() - t0
    ex = state.explore()
    with q.open_study(file) as r:
        th = A.dq.default_thresholds(r, c)
        search_seconds = r.done("search")["seconds"]
    print(f"study: {file}")
    print(f"{c.n_candidates:,} candidates ({'every one' if c.exact else 'sample'}), {len(ex.front):,} Pareto designs, "
          f"{0 if ex.verified is None else len(ex.verified)} verified, {len(th)} threshold sliders")
    print(f"start-up (once, in the background): candidates predicted again in {t_candidates:.1f} s "
          f"(the search stage took {search_seconds:.1f} s with its Pareto filter)")
    page = Page(board)
    key = None
    # the page's first load, as the browser triggers it
    sec, out = page.call(next(k for k in page.map if k.startswith("..explore-status")),
                         {"explore-poll.n_intervals": 1, "explore-key.data": None}, "explore-poll.n_intervals")
    key = out["response"]["explore-key"]["data"]
    x, y = out["response"]["scatter-x"]["value"], out["response"]["scatter-y"]["value"]
    print(f"\n{'interaction':<58s} {'median':>9s}")
    rows = [("first load of Explore (sliders, options)", sec)]
    names = list(th["output"])
    full = [[row.lo, row.hi] for row in th.itertuples()]
    moved = [list(v) for v in full]
    moved[0][1] = float(np.median(c.Y[:, 0]))
    base = {"scatter-x.value": x, "scatter-y.value": y, "brush.data": {}, "polygon.data": None, "filters.value": [],
            "picked.data": None, "threshold.value": list(zip(names, full)), "explore-key.data": key,
            "colour-by.value": "robust_index", "clear-selection.n_clicks": 0}
    count_out = next(k for k in page.map if k.startswith("..threshold-count"))
    sel_out = next(k for k in page.map if k.startswith("..scatter.figure"))
    rows.append(("move a threshold slider: count 10^6 candidates, binding",
                 _median(lambda: page.call(count_out, {**base, "threshold.value": list(zip(names, moved))},
                                           '{"index":"%s","type":"threshold"}.value' % names[0])[0])))
    col = ex.variables[0]
    lo, hi = np.percentile(ex.front[col], [20, 50])
    restyle = [{"dimensions[0].constraintrange": [[float(lo), float(hi)]]}, [0]]
    brush = A.brush_from_restyle(restyle, {}, A.parallel_columns(ex))

    def brush_axis():
        s1, _ = page.call("brush.data", {"parcoords.restyleData": restyle, "brush.data": {}}, "parcoords.restyleData")
        s2, _ = page.call(sel_out, {**base, "brush.data": brush}, "brush.data")
        return s1 + s2

    rows.append(("brush a parallel-coordinates axis: selection, scatter, table", _median(brush_axis)))
    fx, fy = ex.front[x], ex.front[y]
    box = {"range": {"x": [float(fx.min()), float(fx.median())], "y": [float(fy.min()), float(fy.median())]}}
    polygon = A.polygon_from_selection(box, x, y)

    def box_select():
        s1, _ = page.call("polygon.data", {**base, "scatter.selectedData": box}, "scatter.selectedData")
        s2, _ = page.call(sel_out, {**base, "brush.data": brush, "polygon.data": polygon}, "polygon.data")
        return s1 + s2

    rows.append(("draw a box on the scatter: linked selection", _median(box_select)))
    other = next(p for p in ex.outputs if p not in (x, y))
    rows.append(("change the scatter's y index", _median(lambda: page.call(
        sel_out, {**base, "scatter-y.value": other}, "scatter-y.value")[0])))
    rows.append(("filter the front by the thresholds", _median(lambda: page.call(
        sel_out, {**base, "filters.value": ["thresholds"], "threshold.value": list(zip(names, moved))},
        "filters.value")[0])))
    rows.append(("colour the parallel coordinates by k-optimality", _median(lambda: page.call(
        "parcoords.figure", {**base, "colour-by.value": "k_optimality"}, "colour-by.value")[0])))
    pick_row = int(ex.verified["front_row"].iloc[0]) if ex.verified is not None else 0

    def pick():
        s1, _ = page.call("picked.data", {"scatter.clickData": {"points": [{"customdata": [1, pick_row]}]},
                                          "pick-verified.value": None}, "scatter.clickData")
        s2, _ = page.call(next(k for k in page.map if k.startswith("..picked-title")),
                          {"picked.data": {"row": pick_row}}, "picked.data")
        s3, _ = page.call(sel_out, {**base, "picked.data": {"row": pick_row}}, "picked.data")
        return s1 + s2 + s3

    rows.append(("pick a verified design: improvement table, marker", _median(pick)))
    mon = next(k for k in page.map if k.startswith("..monitor"))
    rows.append(("Monitor poll", _median(lambda: page.call(mon, {"monitor-poll.n_intervals": 1,
                                                                 "monitor-history.data": []},
                                                           "monitor-poll.n_intervals")[0])))
    for label, sec in rows:
        print(f"{label:<58s} {sec:>8.3f} s")
    worst = max(s for _, s in rows[1:])
    print(f"\nslowest interaction {worst:.3f} s (target <= 1 s); recounting by predicting again "
          f"would take {t_candidates:.1f} s per slider move: {t_candidates / rows[1][1]:.0f}x slower")


if __name__ == "__main__":
    main()
