"""Design parameters, variants and designs (kcengine.design): a variant against the same vehicle file
edited by hand (json, then the real FMU), the parameter errors, and the designs' defining properties
(levels, strata, the Sobol net's balance) checked from their definitions."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from kcengine.design import (
    DesignParameter,
    DesignParameterError,
    check_parameters,
    full_factorial,
    latin_hypercube,
    parameter_value,
    sobol,
    table_design,
    vehicle_with,
)
from kcengine.errors import VehicleFileError
from kcengine.run.rig import VirtualKCTestRig, run_test
from kcengine.spec import default_workbook
from kcengine.spec.workbook import read_tests
from kcengine.vehicle import load_vehicle, vehicle_schema
from tests.conftest import FMU_PATH, require_built

REPO = Path(__file__).resolve().parents[1]
CAR = REPO / "vehicles" / "compact_car.json"
TIE_ROD_Z = "front.hardpoints.tierod_outer.z"
ARB = "front.anti_roll_bar.torsional_rate_Nm_per_deg"


def test_a_variant_is_the_vehicle_file_edited_by_hand_and_runs_as_it(tmp_path):
    """The variant's checked data equal those of the file edited with json and loaded; on the real FMU
    (the compliant example car) its bounce equals the hand-edited car's bit for bit and differs from
    the base's (the tie rod's height steers the wheel in bounce)."""
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    base = load_vehicle(CAR)
    variant = vehicle_with(base, {TIE_ROD_Z: 310.0, ARB: 21.0}, tmp_path)
    data = json.loads(CAR.read_text())
    data["front"]["hardpoints"]["tierod_outer"][2] = 310.0
    data["front"]["anti_roll_bar"]["torsional_rate_Nm_per_deg"] = 21.0
    by_hand = tmp_path / "by_hand" / "car.json"
    by_hand.parent.mkdir()
    by_hand.write_text(json.dumps(data))
    edited = load_vehicle(by_hand)
    checked = {k: v for k, v in variant.si.items() if k != "source"}
    assert checked == {k: v for k, v in edited.si.items() if k != "source"}
    assert parameter_value(variant, TIE_ROD_Z) == 310.0
    assert "variant: front.hardpoints.tierod_outer.z = 310.0 mm" in variant.source
    assert Path(base.path).read_text() == CAR.read_text()  # the user's file untouched
    test = read_tests(default_workbook())["4.1"]
    with VirtualKCTestRig(FMU_PATH) as rig:
        runs = []
        for car in (variant, edited, base):
            rig.vehicle = car
            runs.append(run_test(rig, test))
    assert np.array_equal(runs[0].data, runs[1].data, equal_nan=True)
    assert not np.array_equal(runs[0].data, runs[2].data, equal_nan=True)
    assert runs[0].vehicle_data["front"]["hardpoints"]["tierod_outer"][2] == 310.0  # the result carries its car


def test_the_same_variant_twice_is_one_file(tmp_path):
    base = load_vehicle(CAR)
    a = vehicle_with(base, {ARB: 18.0}, tmp_path)
    b = vehicle_with(base, {ARB: 18.0}, tmp_path)
    assert a.path == b.path and len(list(tmp_path.iterdir())) == 1


@pytest.mark.parametrize(("parameter", "words"), [
    (DesignParameter("front.anti_roll_bar.torsional_rate_Nm_per_dg", 1, 2), ["no such vehicle-file key", "did you mean",
                                                                            ARB]),
    (DesignParameter("front.hardpoints.lca_outer", 1, 2), ["is a point", "lca_outer.z"]),
    (DesignParameter("front.hardpoints.lca_outer.w", 1, 2), ["coordinate", "got '.w'"]),
    (DesignParameter("name", 1, 2), ["expected a number", "string"]),
    (DesignParameter("front.template", 1, 2), ["expected a number", "enum"]),
    (DesignParameter(ARB, 5, 5), ["lower < upper"]),
    (DesignParameter(ARB, 5, math.inf), ["finite"]),
    (DesignParameter(ARB, 0.0, 5, "log"), ["log scale needs bounds > 0"]),
    (DesignParameter(ARB, 1, 5, "cubic"), ["'linear' or 'log'"]),  # type: ignore[arg-type]
    (DesignParameter("mass.total_kg", 50, 900), ["outside the vehicle file's range", "100"]),
], ids=lambda x: x.key if isinstance(x, DesignParameter) else "")
def test_a_bad_parameter_is_refused_naming_it(parameter, words):
    with pytest.raises(DesignParameterError) as info:
        check_parameters([parameter])
    text = str(info.value)
    assert f"'{parameter.key}'" in text and all(w in text for w in words), text


def test_a_parameter_given_twice_and_a_key_of_another_template_are_refused(tmp_path):
    with pytest.raises(DesignParameterError, match="given twice"):
        check_parameters([DesignParameter(ARB, 1, 2), DesignParameter(ARB, 3, 4)])
    dw_only = "front.hardpoints.uca_front.z"
    with pytest.raises(DesignParameterError, match="a key of front.template = DoubleWishbone"):
        vehicle_with(load_vehicle(CAR), {dw_only: 500.0}, tmp_path)  # a double-wishbone point on a MacPherson car
    dw_number = next(k for k, spec in vehicle_schema().items()
                     if spec.type == "number" and spec.when_values == ("DoubleWishbone",))
    with pytest.raises(DesignParameterError, match=f"'{dw_number}': a key of front.template = DoubleWishbone"):
        vehicle_with(load_vehicle(CAR), {dw_number: 1.0}, tmp_path)
    with pytest.raises(VehicleFileError, match="front.bushings.lca_front.friction_rate_N_per_mm"):  # the check.s rule
        vehicle_with(load_vehicle(CAR), {"front.bushings.lca_front.friction_N": 50.0}, tmp_path)  # no stick rate
    with pytest.raises(DesignParameterError, match="has no value"):
        parameter_value(load_vehicle(CAR), dw_only)


def test_full_factorial_is_every_combination_of_the_levels_on_each_scale():
    p = [DesignParameter(ARB, 10.0, 30.0), DesignParameter("front.spring.rate_N_per_mm", 10.0, 40.0, "log")]
    design = full_factorial(p, [3, 2])
    expected = {(a, b) for a in (10.0, 20.0, 30.0) for b in (10.0, 40.0)}
    assert len(design) == 6 and {tuple(row) for row in design.values} == expected
    middle = full_factorial(p[1:], 3).values[1, 0]
    assert middle == pytest.approx(math.sqrt(10.0 * 40.0), rel=1e-12)  # log scale: the geometric mean
    with pytest.raises(DesignParameterError, match="levels >= 2"):
        full_factorial(p, 1)


def test_a_latin_hypercube_samples_each_stratum_of_each_parameter_once():
    p = [DesignParameter(ARB, 10.0, 30.0), DesignParameter(TIE_ROD_Z, 280.0, 320.0)]
    n = 17
    design = latin_hypercube(p, n, seed=3)
    for j, param in enumerate(p):
        strata = np.floor((design.values[:, j] - param.lower) / (param.upper - param.lower) * n).astype(int)
        assert sorted(strata) == list(range(n))
    assert np.array_equal(design.values, latin_hypercube(p, n, seed=3).values)  # repeatable


def test_a_sobol_design_is_balanced_and_needs_a_power_of_two():
    p = [DesignParameter(ARB, 10.0, 30.0), DesignParameter(TIE_ROD_Z, 280.0, 320.0)]
    design = sobol(p, 32, seed=1)
    for j in range(2):
        for cells in (2, 4, 8):  # a scrambled Sobol net: each elementary interval holds n / cells points
            counts = np.bincount(np.floor(design.unit_points[:, j] * cells).astype(int), minlength=cells)
            assert list(counts) == [32 // cells] * cells
    both = np.floor(design.unit_points * 4).astype(int)  # and 4 x 4 squares of the pair: two each (t = 0)
    assert set(np.unique(both[:, 0] * 4 + both[:, 1], return_counts=True)[1]) == {2}
    with pytest.raises(DesignParameterError, match="power of two.*got 30.*16 or 32"):
        sobol(p, 30)


def test_a_table_of_variants_and_its_errors():
    design = table_design(pd.DataFrame({ARB: [12.0, 18.0, 15.0], TIE_ROD_Z: [300.0, 300.0, 305.0]}))
    assert len(design) == 3 and design.changes(2) == {ARB: 15.0, TIE_ROD_Z: 305.0}
    assert design.frame().index.tolist() == [1, 2, 3]
    with pytest.raises(DesignParameterError, match=f"column '{TIE_ROD_Z}', variant 2"):
        table_design([{ARB: 12.0, TIE_ROD_Z: 300.0}, {ARB: 13.0}])
    with pytest.raises(DesignParameterError, match="no such vehicle-file key"):
        table_design([{"front.nothing": 1.0}])


def test_a_variant_of_a_car_with_a_long_source_keeps_within_the_files_string(tmp_path):
    """The sedans' sources fill most of a vehicle file's 1023-byte string: the variant's names its changes
    first and cuts the base's, so that the check (C and Python: STRING_CAPACITY) takes it."""
    from kcengine.vehicle import STRING_CAPACITY

    base = load_vehicle(REPO / "vehicles" / "sedan_multilink.json")
    assert len(base.source.encode()) > 900
    variant = vehicle_with(base, {"rear.spring.rate_N_per_mm": 61.5, TIE_ROD_Z: 301.0}, tmp_path)
    assert variant.source.startswith("variant: rear.spring.rate_N_per_mm = 61.5 N/mm, ")
    assert len(variant.source.encode()) <= STRING_CAPACITY - 1 and variant.source.endswith("...")
    assert variant.values["rear.spring.rate_N_per_mm"] == 61.5


def test_a_key_of_another_template_is_refused_naming_the_chooser(tmp_path):
    from kcengine.design import check_applies

    with pytest.raises(DesignParameterError, match="a key of front.template = DoubleWishbone; the vehicle "
                                                   "'kcrig example compact car' has front.template = 'MacPhersonStrut'"):
        check_applies(load_vehicle(CAR), "front.hardpoints.uca_front.z")


def test_a_table_column_of_one_value_at_the_schemas_limit_is_taken():
    design = table_design([{"rear.wheel.toe_deg": 5.0, ARB: 12.0}, {"rear.wheel.toe_deg": 5.0, ARB: 14.0}])
    assert design.values[:, 0].tolist() == [5.0, 5.0] and design.parameters[0].upper == 5.0
