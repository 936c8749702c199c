"""Property files out and the reference car in (chassisopt.interchange)."""

from __future__ import annotations

import json
import os
import re
import shutil
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from chassisopt.cli import app
from chassisopt.errors import ConfigError
from chassisopt.interchange import (BUSHING_PARTS, FileHeader, design_components, read_parsfile_tables,
                                    read_property_file, read_reference, write_components)
from chassisopt.interchange.teimorbit import bump_stop_curve, bushing_curve, damper_curve, spring_curve
from chassisopt.records import DecisionRecord
from chassisopt.store import design_key
from chassisopt.study import Study
from chassisopt.vehicle.components import damper_force
from chassisopt.vehicle.full_car import FullCarParameters, FullCarRHS, FullCarRide, RoadTable
from chassisopt.vehicle.quarter_car import QuarterCar
from chassisopt.vehicle.quarter_car.equations import elastic_force
from chassisopt.vehicle.reference_car import BUSHINGS, ReferenceCar

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
HEADER = FileHeader("interchange-test", "0123456789abcdef01234567", "chosen", "2026-12-20", "full_car")


@pytest.fixture(scope="module")
def body():
    return FullCarRide()


def _values(model, rng=None) -> dict[str, float]:
    """The reference design, or a seeded random design of the admissible space."""
    if rng is None:
        return {v.name: v.reference for v in model.space}
    gen = np.random.default_rng(rng)
    return {v.name: float(gen.uniform(v.lower, v.upper)) for v in model.space}


def _rel_err(approx: np.ndarray, exact: np.ndarray) -> float:
    """Largest pointwise |error| / |force|, the force floored at 1 % of the span's peak (zero crossings)."""
    floor = 0.01 * np.max(np.abs(exact))
    return float(np.max(np.abs(approx - exact) / np.maximum(np.abs(exact), floor)))


def _laws(parts):
    """(name, law, curve function) of every component, bushings per direction."""
    for corner, law in parts.springs.items():
        yield f"{corner}_spring", law, spring_curve
    for corner, law in parts.dampers.items():
        yield f"{corner}_damper", law, damper_curve
    for corner, law in parts.bump_stops.items():
        yield f"{corner}_bump_stop", law, bump_stop_curve
    for part, law in parts.bushings.items():
        for axis, direction in law.directions.items():
            yield f"{part}_{axis}", direction, bushing_curve


# ------------------------------------------------------------------------- laws -> files -> curves


@pytest.mark.parametrize("seed", [None, 1, 2])
def test_every_written_curve_reproduces_its_law_within_half_a_percent(tmp_path, body, seed):
    parts = design_components(body, _values(body, seed))
    paths = write_components(tmp_path, body, _values(body, seed), HEADER)
    read = {p.stem: read_property_file(p) for p in paths}
    blocks = {"x": "FX_CURVE", "y": "FY_CURVE", "z": "FZ_CURVE"}
    checked = 0
    for name, law, _ in _laws(parts):
        part, _, axis = name.rpartition("_")
        pf = read[part] if part in BUSHING_PARTS else read[name]
        curve = pf.curves[blocks[axis]] if part in BUSHING_PARTS else pf.curves["CURVE"]
        lo, hi = law.curve_range
        grid = np.linspace(lo, hi, 4001)
        assert curve.x[0] <= lo + 1e-9 and curve.x[-1] >= hi - 1e-9, name  # 10 digits in mm
        err = _rel_err(np.interp(grid, curve.x, curve.y), law.force(grid))
        assert err < 5e-3, (name, err)
        checked += 1
    assert checked == 2 + 2 + 2 + 8


def test_quarter_car_components_are_one_corner(tmp_path):
    qc = QuarterCar()
    paths = write_components(tmp_path, qc, _values(qc, 3), HEADER)
    assert sorted(p.name for p in paths) == ["front_bump_stop.bum", "front_damper.dpr", "front_spring.spr"]
    parts = design_components(qc, _values(qc, 3))
    spring = parts.springs["front"]
    curve = read_property_file(tmp_path / "front_spring.spr").curves["CURVE"]
    grid = np.linspace(*spring.curve_range, 2001)
    assert _rel_err(np.interp(grid, curve.x, curve.y), spring.force(grid)) < 5e-3


def test_carsim_tables_reproduce_the_laws_compression_positive(tmp_path, body):
    values = _values(body, 4)
    parts = design_components(body, values)
    (path,) = write_components(tmp_path, body, values, HEADER, to="carsim")
    text = path.read_text()
    assert text.startswith("PARSFILE\n") and HEADER.design_key in text and HEADER.date in text
    tables = read_parsfile_tables(path)
    assert len(tables) == 2 + 2 + 2 + 8
    for corner, law in parts.dampers.items():
        x, y = tables[("DAMPER_FORCE_TABLE", corner)]
        grid = np.linspace(-law.max_speed, law.max_speed, 3001)
        # compression rate c = -v, compression force -F(v)
        assert _rel_err(np.interp(grid, x, y), -law.force(-grid)) < 5e-3
        assert np.interp(0.5, x, y) > 0
    for corner, law in parts.springs.items():
        x, y = tables[("SPRING_FORCE_TABLE", corner)]
        grid = np.linspace(*law.curve_range, 2001)
        assert _rel_err(np.interp(grid, x, y), law.force(grid)) < 5e-3
    for part, law in parts.bushings.items():
        for axis, d in law.directions.items():
            x, y = tables[("BUSHING_FORCE_TABLE", part, axis)]
            grid = np.linspace(*d.curve_range, 2001)
            assert _rel_err(np.interp(grid, x, y), d.force(grid)) < 5e-3


# ------------------------------------------------------------------------- round trips


def _curves_agree(parts_a, parts_b) -> None:
    laws_b = {name: law for name, law, _ in _laws(parts_b)}
    for name, law, _ in _laws(parts_a):
        grid = np.linspace(*law.curve_range, 2001)
        assert _rel_err(laws_b[name].force(grid), law.force(grid)) < 5e-3, name


def test_laws_to_files_to_laws_within_half_a_percent(tmp_path, body):
    values = _values(body, 5)
    paths = write_components(tmp_path, body, values, HEADER)
    found = read_reference(paths, "full_car_ride")
    assert not [line for line in found.lines if line.startswith("not mapped") and "engagement" not in line], \
        found.lines
    # every design variable but the damper ratios comes back as itself
    for name, value in values.items():
        if "damper" not in name:
            assert found.values[name] == pytest.approx(value, rel=5e-3), name
    car = ReferenceCar()
    for name in ("bump_stop_max_force", "bump_stop_range", "bushing_progressive_range", "bushing_loss_factor"):
        assert found.car[name] == pytest.approx(getattr(car, name), rel=5e-3), name
    # the dampers: the fitted law is the car's new reference, the ratio 1
    again = FullCarRide(FullCarParameters(car=car.evolve(**found.car)))
    recovered = {**values, **found.values}
    _curves_agree(design_components(body, values), design_components(again, recovered))


def _write_teimorbit(path: Path, file_type: str, blocks: dict[str, tuple[str, np.ndarray, np.ndarray]],
                     length: str = "meter", force: str = "kilo_newton", scale=(1.0, 1e-3), extra: str = "") -> None:
    """A property file written here, by hand (metres and kilonewtons), not by the export code."""
    text = [f"[MDI_HEADER]\nFILE_TYPE = '{file_type}'\nFILE_VERSION = 4.0\nFILE_FORMAT = 'ASCII'",
            f"[UNITS]\nLENGTH = '{length}'\nFORCE = '{force}'\nANGLE = 'degrees'\nMASS = 'kg'\nTIME = 'second'",
            extra]
    for block, (cols, x, y) in blocks.items():
        text.append(f"[{block}]\n{{ {cols} }}\n" + "\n".join(f"{a * scale[0]:.12g} {b * scale[1]:.12g}"
                                                              for a, b in zip(x, y)))
    path.write_text("\n".join(t for t in text if t) + "\n")


def test_files_to_laws_to_files_within_half_a_percent(tmp_path, body):
    """Files in metres and kilonewtons -> the reader -> laws -> files in mm and N: the same curves."""
    source = design_components(body, _values(body, 6))
    src = tmp_path / "src"
    src.mkdir()
    names = []
    for corner in ("front", "rear"):
        d, f = spring_curve(source.springs[corner])
        _write_teimorbit(src / f"{corner}_spring.spr", "spr", {"CURVE": ("disp force", d, f)},
                         extra="[SPRING_DATA]\nFREE_LENGTH = 0.3")
        v, f = damper_curve(source.dampers[corner])
        _write_teimorbit(src / f"{corner}_damper.dpr", "dpr", {"CURVE": ("vel force", v, f)})
        p, f = bump_stop_curve(source.bump_stops[corner])
        _write_teimorbit(src / f"{corner}_bump_stop.bum", "bum", {"CURVE": ("disp force", p, f)})
        names += [f"{corner}_spring.spr", f"{corner}_damper.dpr", f"{corner}_bump_stop.bum"]
    for part, law in source.bushings.items():
        blocks = {f"F{a.upper()}_CURVE": (f"{a} f{a}", *bushing_curve(d)) for a, d in law.directions.items()}
        _write_teimorbit(src / f"{part}.bus", "bus", blocks)
        names.append(f"{part}.bus")
    found = read_reference([src / n for n in names], "full_car_ride")
    model = FullCarRide(FullCarParameters(car=ReferenceCar().evolve(**found.car)))
    values = {**_values(model), **found.values}
    out = tmp_path / "out"
    write_components(out, model, values, HEADER)
    for n in names:
        original = read_property_file(src / n)
        again = read_property_file(out / n)
        for block, curve in original.curves.items():
            back = again.curves[block]
            assert _rel_err(np.interp(curve.x, back.x, back.y), curve.y) < 5e-3, (n, block)


def test_bump_stop_file_round_trip(tmp_path, body):
    stop = design_components(body, _values(body, 7)).bump_stops["rear"]
    write_components(tmp_path, body, _values(body, 7), HEADER)
    found = read_reference([tmp_path / "rear_bump_stop.bum"], "full_car_ride")
    assert found.values["rear_bump_stop_exponent"] == pytest.approx(stop.exponent, rel=5e-3)
    assert found.car["bump_stop_max_force"] == pytest.approx(stop.max_force, rel=5e-3)
    assert found.car["bump_stop_range"] == pytest.approx(stop.stop_range, rel=5e-3)
    assert any(line.startswith("not mapped: rear_bump_stop_engagement") for line in found.lines)


# ------------------------------------------------------------------------- the model's own law, read independently


def _minimal_teimorbit(path: Path) -> dict[str, object]:
    """An independent, minimal TeimOrbit reader: blocks of KEY = value, and { } tables, in the file's units."""
    out: dict[str, object] = {}
    block = None
    for raw in path.read_text().splitlines():
        line = raw.split("$", 1)[0].strip()
        if not line or line.startswith("'") or line == "(COMMENTS)" or line == "{comment_string}":
            continue
        if line.startswith("["):
            block = line.strip("[]")
        elif line.startswith("{"):
            out[block] = []
        elif "=" in line:
            key, value = (s.strip() for s in line.split("=", 1))
            out[f"{block}.{key}"] = value.strip("'")
        else:
            out[block].append([float(v) for v in line.split()])  # type: ignore[union-attr]
    return out


def _decision(study, chosen, balanced, chosen_row: int, balanced_row: int) -> dict:
    """A decide stage's stored summary naming two designs (the export reads nothing else)."""
    return DecisionRecord(chosen_row=chosen_row, balanced_row=balanced_row, pick="mean",
                          x_chosen=dict(zip(study.space.names, chosen)),
                          x_balanced=dict(zip(study.space.names, balanced)), average_improvement=0.0,
                          balanced_average_improvement=0.0, delta={}, table="", balanced_table="",
                          k_optimality={}, max_k_optimality=0, knee_row=chosen_row,
                          chosen_k_optimality=0).to_record()[0]


@pytest.fixture(scope="module")
def finished_body_study(tmp_path_factory):
    """A body-suspension ride study whose decide stage holds a chosen and a balanced design (no simulation).

    ``full_car_ride`` has the 36 variables and the components of ``full_car`` without the J-turn, whose
    targets would cost ``init`` a handling simulation.
    """
    folder = tmp_path_factory.mktemp("body")
    assert CliRunner().invoke(app, ["init", "full_car_ride", str(folder)]).exit_code == 0
    study = Study.open(folder)
    gen = np.random.default_rng(11)
    X = np.array([[gen.uniform(v.lower, v.upper) for v in study.space] for _ in range(3)])
    fp = study.model.fingerprint()
    with study.store() as store:
        store.set_meta(digest=study.digest())
        store.put_designs("verify", X, [design_key(fp, x) for x in X])
        store.set_stage("decide", "done", **_decision(study, X[1], X[2], 1, 2))
    return folder, X


def test_exported_chosen_design_matches_the_models_own_laws_at_three_points(tmp_path, finished_body_study):
    folder, X = finished_body_study
    out = tmp_path / "adams"
    result = CliRunner().invoke(app, ["export", str(folder), "--design", "chosen", "--to", "teimorbit",
                                      "--output", str(out)])
    assert result.exit_code == 0, result.output
    study = Study.open(folder)
    key = design_key(study.model.fingerprint(), X[1])
    files = sorted(out.iterdir())
    assert len(files) == 2 + 2 + 2 + 4
    for f in files:
        head = f.read_text().splitlines()[:3]
        assert "body-suspension" in head[0] or folder.name in head[0]
        assert key in head[1] and re.search(r"\d{4}-\d\d-\d\d", head[2]), f

    # the model's own laws: the ride model's right-hand side for this design
    ride = FullCarRide()
    values = dict(zip(study.space.names, X[1]))
    x = np.array([[values[v.name] for v in ride.space]])
    d = ride.designs(x)
    rhs = FullCarRHS(ride.car, ride.assembly, d, RoadTable(1e-3, np.zeros((2, 16)), 1.0, 10.0))
    for k, corner in ((0, "front"), (2, "rear")):
        spring = _minimal_teimorbit(out / f"{corner}_spring.spr")
        assert spring["UNITS.LENGTH"] == "mm" and spring["UNITS.FORCE"] == "newton"
        table = np.array(spring["CURVE"])
        k_s, x_it = d.spring_stiffness[0, k], d.bump_engagement[0, k]
        d0 = rhs.preload[k, 0] / k_s  # the design position on the curve (compression from free length)
        assert float(spring["SPRING_DATA.FREE_LENGTH"]) == pytest.approx(1e3 * d0, rel=1e-6)
        for jounce in (-0.05, x_it + 0.5 * ride.car.bump_stop_range, x_it + ride.car.bump_stop_range):
            jz = np.zeros((4, 1))
            jz[k, 0] = jounce
            model = rhs.suspension_elastic(jz)[k, 0]
            assert np.interp(1e3 * (jounce + d0), table[:, 0], table[:, 1]) == pytest.approx(model, rel=5e-3)
        stop = np.array(_minimal_teimorbit(out / f"{corner}_bump_stop.bum")["CURVE"])
        for p in (0.3, 0.7, 1.0):
            jz = np.zeros((4, 1))
            jz[k, 0] = x_it + p * ride.car.bump_stop_range
            model = rhs.suspension_elastic(jz)[k, 0] - rhs.preload[k, 0] - k_s * jz[k, 0]
            assert np.interp(1e3 * p * ride.car.bump_stop_range, stop[:, 0], stop[:, 1]) == \
                pytest.approx(model, rel=5e-3)
        damper = np.array(_minimal_teimorbit(out / f"{corner}_damper.dpr")["CURVE"])
        c_b, c_r, r_h, v0, eps, v_eps = (np.ravel(a)[k] if np.ndim(a) else a for a in rhs.damper)
        for v in (-0.6, 0.05, 1.0):
            model = damper_force(v, c_b, c_r, r_h, v0, knee_smoothing=eps, sign_smoothing=v_eps)
            assert np.interp(1e3 * v, damper[:, 0], damper[:, 1]) == pytest.approx(float(model), rel=5e-3)
    for j, name in enumerate(BUSHINGS):
        part, axis = name.rsplit("_", 1)
        table = np.array(_minimal_teimorbit(out / f"{part}.bus")[f"F{axis.upper()}_CURVE"])
        x_b = d.bushing_linear_limit[0, j]
        for defl in (-0.5 * x_b, x_b + 0.5 * ride.car.bushing_progressive_range,
                     -(x_b + ride.car.bushing_progressive_range)):
            xz = np.zeros((16, 1))
            xz[j, 0] = defl
            model = rhs.bushing_elastic(xz)[j, 0]
            assert np.interp(1e3 * defl, table[:, 0], table[:, 1]) == pytest.approx(model, rel=5e-3), name


def test_export_balanced_and_a_verified_row_and_their_keys(tmp_path, finished_body_study):
    folder, X = finished_body_study
    study = Study.open(folder)
    for design, row in (("balanced", 2), ("0", 0)):
        out = tmp_path / design
        result = CliRunner().invoke(app, ["export", str(folder), "--design", design, "--to", "carsim",
                                          "--output", str(out)])
        assert result.exit_code == 0, result.output
        assert design_key(study.model.fingerprint(), X[row]) in (out / "chassisopt.par").read_text()
    result = CliRunner().invoke(app, ["export", str(folder), "--design", "7", "--to", "teimorbit"])
    assert result.exit_code == 2 and "verified row 7 does not exist (3 verified designs" in result.output
    result = CliRunner().invoke(app, ["export", str(folder), "--to", "fmu"])
    assert result.exit_code == 2 and "is not an FMU" in result.output


# ------------------------------------------------------------------------- the reference damper


def test_reference_damper_example_is_fitted_within_3_percent(tmp_path):
    result = CliRunner().invoke(app, ["init", "full_car", str(tmp_path / "s"), "--reference-from",
                                      str(EXAMPLES / "reference_damper.dpr")])
    assert result.exit_code == 0, result.output
    fitted = [line for line in result.output.splitlines() if line.startswith("fitted:")]
    assert len(fitted) == 1, result.output
    error = float(re.search(r"max ([0-9.]+) % of the peak force", fitted[0]).group(1))
    assert error < 3.0
    study = Study.open(tmp_path / "s")
    car = study.model.model.ride.car if hasattr(study.model, "model") else study.model.ride.car
    assert 1000.0 < car.front_damper_bump_low_speed < 1500.0 and 2500.0 < car.front_damper_rebound_low_speed < 3500.0
    assert car.rear_damper_bump_low_speed == ReferenceCar().rear_damper_bump_low_speed
    assert study.space["front_damper_bump_low_speed_ratio"].reference == 1.0


def test_a_damper_that_stops_short_of_the_knee_is_one_line(tmp_path):
    v = np.linspace(-0.1, 0.1, 11)
    _write_teimorbit(tmp_path / "front_damper.dpr", "dpr", {"CURVE": ("vel force", v, 2000.0 * v)})
    with pytest.raises(ConfigError, match="needs both directions beyond the knee speed 0.13 m/s"):
        read_reference([tmp_path / "front_damper.dpr"], "full_car")


# ------------------------------------------------------------------------- bad files


_GOOD = """[MDI_HEADER]
FILE_TYPE = 'dpr'
FILE_VERSION = 4.0
FILE_FORMAT = 'ASCII'
[UNITS]
LENGTH = 'mm'
FORCE = 'newton'
TIME = 'second'
[CURVE]
{ vel force }
-1000.0 -600.0
-200.0 -200.0
0.0 0.0
200.0 500.0
1000.0 1300.0
"""


@pytest.mark.parametrize("old, new, line, key", [
    ("FILE_TYPE = 'dpr'\n", "", 2, "MDI_HEADER.FILE_TYPE"),                          # broken header
    ("[MDI_HEADER]\n", "[HEADER]\n", 1, "MDI_HEADER"),                               # broken header
    ("200.0 500.0\n", "-300.0 500.0\n", 14, "CURVE.vel"),                            # non-monotonic
    ("200.0 500.0\n", "200.0 -500.0\n", 14, "CURVE.force"),                          # non-monotonic force
    ("TIME = 'second'\n", "TIME = 'second'\nLENGTH = 'meter'\n", 9, "UNITS.LENGTH"),  # mixed units
    ("{ vel force }", "{ vel(m/s) force }", 10, "CURVE.vel(m/s)"),                    # mixed units
    ("[UNITS]\nLENGTH = 'mm'\nFORCE = 'newton'\nTIME = 'second'\n", "", 11, "UNITS"),  # missing block
    ("[CURVE]\n{ vel force }\n-1000.0 -600.0\n-200.0 -200.0\n0.0 0.0\n200.0 500.0\n1000.0 1300.0\n", "", 8,
     "CURVE"),                                                                        # missing block
    ("LENGTH = 'mm'", "LENGTH = 'furlong'", 6, "UNITS.LENGTH"),                        # unknown unit
])
def test_a_bad_property_file_is_one_line_naming_file_line_and_key(tmp_path, old, new, line, key):
    assert old in _GOOD
    path = tmp_path / "front_damper.dpr"
    path.write_text(_GOOD.replace(old, new, 1))
    result = CliRunner().invoke(app, ["init", "full_car", str(tmp_path / "s"), "--reference-from", str(path)])
    out = result.output.strip()
    assert result.exit_code == 2, out
    assert len(out.splitlines()) == 1 and "Traceback" not in out
    assert out.startswith(f"error: {path}:{line}: {key}: "), out
    assert not (tmp_path / "s").exists()


def test_the_good_file_of_the_bad_file_cases_is_read(tmp_path):
    path = tmp_path / "front_damper.dpr"
    path.write_text(_GOOD)
    curve = read_property_file(path, file_type="dpr").curves["CURVE"]
    assert curve.x[-1] == pytest.approx(1.0) and curve.y[-1] == pytest.approx(1300.0)


def test_unmappable_files_are_said_so(tmp_path, body):
    write_components(tmp_path, body, _values(body), HEADER)
    (tmp_path / "damper.dpr").write_text((tmp_path / "front_damper.dpr").read_text().replace("front", "F"))
    (tmp_path / "spare_bushing.bus").write_text((tmp_path / "lca_front_bushing.bus").read_text())
    found = read_reference([tmp_path / "damper.dpr", tmp_path / "spare_bushing.bus"], "full_car")
    assert found.lines == [
        f"not mapped: {tmp_path / 'damper.dpr'}: neither its name nor its comments say front or rear "
        "(which corner it is)",
        f"not mapped: {tmp_path / 'spare_bushing.bus'}: its name must hold one of {', '.join(BUSHING_PARTS)}"]
    with pytest.raises(ConfigError, match="has no spring, damper or bushing laws"):
        read_reference([tmp_path / "front_damper.dpr"], "zdt1")


# ------------------------------------------------------------------------- FMU start values

sys.path.insert(0, str(Path(__file__).parent))


@pytest.fixture(scope="module")
def fmu_study(tmp_path_factory):
    pytest.importorskip("fmpy")
    if not (os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")):
        pytest.skip("no C compiler to build the test FMU")
    from fixtures.build_fmu import build_quarter_car_fmu
    from test_fmu import _without_unused_indexes, quarter_car_study

    fmu = build_quarter_car_fmu(tmp_path_factory.mktemp("fmu"))
    folder = tmp_path_factory.mktemp("fmu_study")
    path = quarter_car_study(folder, fmu, conditions=("cleat_30",))
    _without_unused_indexes(path)
    study = Study.open(path)
    x = np.array([v.lower + 0.25 * (v.upper - v.lower) for v in study.space])
    with study.store() as store:
        store.set_meta(digest=study.digest())
        store.set_stage("decide", "done", **_decision(study, x, x, 0, 0))
    return path, study, x


def test_fmu_start_values_use_the_fmus_own_names(tmp_path, fmu_study):
    from chassisopt.simulate.fmu import fmu_variables

    path, study, x = fmu_study
    result = CliRunner().invoke(app, ["export", str(path), "--to", "fmu", "--output", str(tmp_path)])
    assert result.exit_code == 0, result.output
    data = json.loads((tmp_path / "start_values.json").read_text())
    toml_text = (tmp_path / "start_values.toml").read_text()
    assert tomllib.loads(toml_text) == data["start_values"]
    assert data["design_key"] == design_key(study.model.fingerprint(), x) and data["design_key"] in toml_text
    names = set(fmu_variables(getattr(study.model, "model", study.model).path))
    assert set(data["start_values"]) <= names
    start = data["start_values"]
    values = dict(zip(study.space.names, x))
    assert start["spring_stiffness"] == pytest.approx(values["spring_stiffness"] * 1000.0)
    assert start["damper_rebound_low_speed"] == pytest.approx(values["damper_rebound_low_speed_ratio"] * 3000.0)
    assert start["internal_step"] == pytest.approx(2.5e-4)


def test_quarter_car_spring_file_is_the_models_own_law(tmp_path):
    from chassisopt.vehicle.quarter_car import QuarterCarParameters

    qc = QuarterCar(QuarterCarParameters(bump_stop_beyond_max_stiffness=2e6))
    values = _values(qc, 8)
    write_components(tmp_path, qc, values, HEADER)
    table = np.array(_minimal_teimorbit(tmp_path / "front_spring.spr")["CURVE"])
    x = np.array([[values[v.name] for v in qc.space]])
    d = qc._designs(x)
    p = qc.parameter_set
    d0 = p.spring_preload / d.stiffness[0]
    top = d.bump_engagement[0] + 1.2 * p.bump_stop_range  # past full compression: the steep term
    for jounce in (-0.06, d.bump_engagement[0] + 0.5 * p.bump_stop_range, top):
        model = p.spring_preload + elastic_force(p, d, np.array([jounce]))[0][0]
        assert np.interp(1e3 * (jounce + d0), table[:, 0], table[:, 1]) == pytest.approx(model, rel=5e-3)


def test_a_tyre_file_is_the_handling_models_tyre(tmp_path):
    import chassisopt

    tir = Path(chassisopt.__file__).parent / "data" / "pacejka2006_205_60r15.tir"
    found = read_reference([tir], "full_car")
    assert found.parameters == {"tyre_file": str(tir.resolve())}
    assert read_reference([tir], "quarter_car").lines == [
        f"not mapped: {tir}: the quarter_car model has no Magic Formula tyre"]


@pytest.mark.parametrize("args, message", [
    (["--design", "balanced"], "--design balanced: goes with --to"),
    (["--to", "carsim", "--all"], "--to and --all: give one of them"),
    (["--to", "adams"], "--to: 'adams' is not one of teimorbit, carsim, fmu"),
])
def test_export_options_are_checked(finished_body_study, args, message):
    folder, _ = finished_body_study
    result = CliRunner().invoke(app, ["export", str(folder), *args])
    assert result.exit_code == 2 and message in result.output, result.output


def test_a_bad_parsfile_table_is_one_line_naming_file_line_and_keyword(tmp_path):
    from chassisopt.errors import StudyFileError

    path = tmp_path / "bad.par"
    path.write_text("PARSFILE\nSPRING_FORCE_TABLE front\n10, 100\n5, 200\nENDTABLE\nEND\n")
    with pytest.raises(StudyFileError, match=re.escape(f"{path}:4: SPRING_FORCE_TABLE front: non-monotonic")):
        read_parsfile_tables(path)
    path.write_text("PARSFILE\nDAMPER_FORCE_TABLE rear\n10, 100\n20, 200\nEND\n")
    with pytest.raises(StudyFileError, match=re.escape(f"{path}:5: DAMPER_FORCE_TABLE rear: no ENDTABLE before 'END'")):
        read_parsfile_tables(path)
