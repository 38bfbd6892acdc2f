"""Sensitivity (kcengine.design.sensitivity): Sobol indices and regression coefficients against their
closed forms for functions of the design parameters, and the one-at-a-time tornado on the real FMU."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from kcengine.design import (
    DesignParameter,
    DesignParameterError,
    latin_hypercube,
    one_at_a_time,
    regression_indices,
    run_design,
    saltelli,
    sobol,
    sobol_indices,
    tornado,
    tornado_figure,
)
from kcengine.run.rig import VirtualKCTestRig, run_test
from kcengine.spec import default_workbook
from kcengine.spec.workbook import read_tests
from kcengine.vehicle import load_vehicle
from tests.conftest import FMU_PATH, require_built

CAR = Path(__file__).resolve().parents[1] / "vehicles" / "compact_car.json"
ARB = "front.anti_roll_bar.torsional_rate_Nm_per_deg"
TIE_ROD_Z = "front.hardpoints.tierod_outer.z"
SPRING = "front.spring.rate_N_per_mm"
PARAMS = [DesignParameter(ARB, 10.0, 30.0), DesignParameter(TIE_ROD_Z, 290.0, 310.0)]


def test_sobol_indices_of_an_additive_function_are_its_variance_shares():
    """y = 2 u1 + 4 u2^2 with u the parameters' fractions of their ranges, uniform: Var(2 u1) = 1/3,
    Var(4 u2^2) = 16 (1/5 - 1/9) = 64/45; additive, so first-order and total indices both equal the
    shares. Within three of SALib's confidence half-widths and a sampling allowance."""
    design = saltelli(PARAMS, 1024, seed=7)
    u1 = (design.values[:, 0] - 10.0) / 20.0
    u2 = (design.values[:, 1] - 290.0) / 20.0
    found = sobol_indices(design, 2 * u1 + 4 * u2**2)
    shares = np.array([1 / 3, 64 / 45]) / (1 / 3 + 64 / 45)
    for column in ("S1", "ST"):
        error = np.abs(found[column].to_numpy() - shares)
        assert (error < 3 * found[f"{column}_conf"].to_numpy() + 0.01).all(), (column, found)
    assert len(design) == 1024 * (2 + 2)


def test_regression_coefficients_of_a_linear_function_are_its_standardized_slopes():
    """y = 3 x1 - 0.5 x2 on a Latin hypercube: SRC_i = c_i sd(x_i) / sd(y) exactly (R² = 1); a log-scale
    parameter enters as its logarithm (y linear in log x3)."""
    params = [*PARAMS, DesignParameter(SPRING, 10.0, 40.0, "log")]
    design = latin_hypercube(params, 64, seed=2)
    x = design.values
    y = 3 * x[:, 0] - 0.5 * x[:, 1] + 2.0 * np.log(x[:, 2])
    found = regression_indices(design, y)
    xs = np.column_stack([x[:, 0], x[:, 1], np.log(x[:, 2])])
    expected = np.array([3.0, -0.5, 2.0]) * xs.std(axis=0) / y.std()
    assert np.allclose(found["SRC"], expected, rtol=1e-9, atol=1e-12) and found["R2"].iloc[0] == pytest.approx(1.0)
    assert found["spearman"].iloc[0] > 0.9  # the dominant one ranks the metric almost alone


def test_sensitivity_refuses_a_wrong_design_or_missing_values():
    with pytest.raises(DesignParameterError, match="need a Saltelli design.*got a Sobol design"):
        sobol_indices(sobol(PARAMS, 8), np.zeros(8))
    design = latin_hypercube(PARAMS, 8)
    y = np.arange(8.0)
    y[3] = np.nan
    with pytest.raises(DesignParameterError, match="variants 4 have no value"):
        regression_indices(design, y)
    with pytest.raises(DesignParameterError, match="one value per variant \\(8\\), got 3"):
        regression_indices(design, [1.0, 2.0, 3.0])


def test_a_tornado_on_the_real_fmu_swings_as_the_springs_and_starts_from_the_base_car():
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    bounce = read_tests(default_workbook())["4.1"]
    base = load_vehicle(CAR)
    design = one_at_a_time(base, [DesignParameter(SPRING, 20.0, 36.0), DesignParameter(TIE_ROD_Z, 290.0, 310.0)])
    assert len(design) == 5 and design.changes(0) == {SPRING: 28.0, TIE_ROD_Z: 300.0}
    run = run_design(design, [bounce], base, fmu_path=FMU_PATH)
    rate = "4.1 wheel rate FL [N/mm]"
    frame = tornado(run, rate)
    by_key = frame.set_index("parameter")
    assert by_key.loc[SPRING, "swing"] > 0  # a stiffer spring, a stiffer wheel
    assert abs(by_key.loc[TIE_ROD_Z, "swing"]) < 0.05 * by_key.loc[SPRING, "swing"]  # the tie rod hardly
    assert frame["parameter"].iloc[0] == SPRING  # the largest swing first
    with VirtualKCTestRig(FMU_PATH, vehicle=CAR) as rig:  # variant 1 is the base car, run as the user would
        from kcengine.analysis.metrics import standard_metrics

        plain = standard_metrics(run_test(rig, bounce))
    expected = plain[(plain.metric == "wheel rate") & (plain.location == "FL")].value.iloc[0]
    assert frame["base"].iloc[0] == expected
    png = io.BytesIO()
    tornado_figure(frame, rate).savefig(png, format="png")
    image = Image.open(io.BytesIO(png.getvalue()))
    assert image.size[0] > 300 and image.size[1] > 100
