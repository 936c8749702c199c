"""The .tir reader: the shipped file, a user's file, and errors that name file, line and key."""

from __future__ import annotations

from importlib import resources

import numpy as np
import pytest

from chassisopt.errors import ConfigError
from chassisopt.vehicle.magic_formula import SHIPPED_TYRE, MagicFormulaTyre
from chassisopt.vehicle.tir import read_tir

SHIPPED = resources.files("chassisopt.data") / SHIPPED_TYRE

MINIMAL = """[MDI_HEADER]
FILE_TYPE = 'tir'   $ a comment
[UNITS]
LENGTH = 'meter'
FORCE = 'newton'
[DIMENSION]
UNLOADED_RADIUS = 0.3
[VERTICAL]
FNOMIN = 4000
[LONGITUDINAL_COEFFICIENTS]
PCX1 = 1.6
PDX1 = 1.0
PKX1 = 20.0
[LATERAL_COEFFICIENTS]
PCY1 = 1.3          ! trailing comment
PDY1 = 1.0
PKY1 = -15.0
PKY2 = 2.0
"""


def test_shipped_file_holds_the_table_a31_set():
    tir = read_tir(SHIPPED)
    assert tir.values["FNOMIN"] == 4000.0 and tir.values["UNLOADED_RADIUS"] == 0.313
    assert tir.values["PDY1"] == -0.990 and tir.values["PKY1"] == -14.95 and tir.values["PKX1"] == 21.51
    assert tir.strings["PROPERTY_FILE_FORMAT"] == "MF_05"
    assert tir.lines["FNOMIN"] > 1


def test_a_users_file_gives_its_forces(tmp_path):
    path = tmp_path / "mine.tir"
    path.write_text(MINIMAL)
    tyre = MagicFormulaTyre.from_tir(path)
    assert tyre.source == str(path)
    # missing coefficients are 0, missing scaling factors 1: F_y = D sin(C atan(B α)), B = K/(C D)
    alpha = 0.05
    d, c = 4000.0, 1.3
    k = -15.0 * 4000.0 * np.sin(2 * np.arctan(0.5))
    expected = d * np.sin(c * np.arctan(k / (c * d) * alpha))
    np.testing.assert_allclose(tyre.lateral_force(alpha, 4000.0), expected, rtol=1e-12)


@pytest.mark.parametrize("change, message", [
    (("PDY1 = 1.0", "PDY1 = one"), r"mine.tir:16: PDY1 = 'one' is not a number"),
    (("PKY2 = 2.0", "PKY2 = 2.0\nPCY1 = 1.2"), r"mine.tir:19: PCY1 appears twice \(first on line 15\)"),
    (("PKY2 = 2.0\n", ""), r"mine.tir: required key PKY2 is missing"),
    (("FORCE = 'newton'", "FORCE = 'kN'"), r"mine.tir:5: FORCE = 'kN': only SI tyre files are read"),
    (("PCX1 = 1.6", "PCX1 1.6"), r"mine.tir:11: expected '\[SECTION\]' or 'KEY = value', got 'PCX1 1.6'"),
    (("PKX1 = 20.0", "PKX1 = inf"), r"mine.tir:13: PKX1 = inf must be finite"),
])
def test_errors_name_file_line_and_key(tmp_path, change, message):
    path = tmp_path / "mine.tir"
    path.write_text(MINIMAL.replace(*change))
    with pytest.raises(ConfigError, match=message):
        read_tir(path)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(ConfigError, match="nowhere.tir: cannot read the tyre property file"):
        MagicFormulaTyre.from_tir(tmp_path / "nowhere.tir")
