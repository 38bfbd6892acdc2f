"""Hysteresis width at set-up (kcengine.correlation.loops): closed-form loops, then friction in the real FMU."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kcengine import CreateKCTest, VirtualKCTestRig
from kcengine.correlation.compare import compare
from kcengine.correlation.loops import branches, hysteresis_width
from tests.conftest import FMU_PATH, require_built
from tests.correlation_measure import measure, vehicle_file


def triangle(t: np.ndarray, period: float, up: float, down: float) -> np.ndarray:
    """0 -> +up -> -down -> 0 per period (the rig's cycle, possibly asymmetric)."""
    phase = np.mod(t, period) / period
    return np.interp(phase, [0.0, 0.25, 0.75, 1.0], [0.0, up, -down, 0.0])


def direction(x: np.ndarray) -> np.ndarray:
    """sign(dx/dt) of a sampled x, the sign of the step that reaches each sample (the first takes the next)."""
    d = np.sign(np.diff(x))
    return np.concatenate([[d[0]], d])


def test_a_coulomb_loop_gives_its_friction_level():
    t = np.linspace(0.0, 120.0, 12001)
    x = triangle(t, 60.0, 50.0, 50.0)
    h = 7.5
    y = 2.0 * x + h * direction(x)
    loop = hysteresis_width(x, y)
    assert loop.width == pytest.approx(h, rel=1e-9)
    assert loop.rising == pytest.approx(h, abs=1e-9) and loop.falling == pytest.approx(-h, abs=1e-9)


def test_an_asymmetric_loop_is_measured_where_it_is():
    """Asymmetric sweep (+50/-30), curved branches, a loop centre off zero, a rising branch 3 above and a
    falling one 1 below the centre line: width 2 = (3 + 1) / 2, each branch found at its own height."""
    t = np.linspace(0.0, 180.0, 9001)
    x = triangle(t, 60.0, 50.0, 30.0)
    up, down = 3.0, 1.0
    centre = 4.0 + 0.8 * x + 0.01 * x**2
    y = centre + np.where(direction(x) > 0, up, -down)
    loop = hysteresis_width(x, y)
    assert loop.width == pytest.approx(0.5 * (up + down), rel=1e-6)
    assert loop.rising == pytest.approx(4.0 + up, abs=1e-3)
    assert loop.falling == pytest.approx(4.0 - down, abs=1e-3)
    assert (loop.n_rising, loop.n_falling) == (3, 3)  # the virgin branch left out, the last return counted


def test_the_virgin_branch_is_left_out():
    """A friction element starts at the loop's centre: its first branch from set-up lies between the
    others. Counted in, the rising value at set-up would be the mean of h and 0."""
    t = np.linspace(0.0, 120.0, 6001)
    x = triangle(t, 60.0, 40.0, 40.0)
    h = 5.0
    y = 1.5 * x + h * direction(x)
    first_peak = int(np.argmax(x))
    y[: first_peak + 1] = 1.5 * x[: first_peak + 1] + h * np.clip(x[: first_peak + 1] / 40.0, 0, 1)
    assert hysteresis_width(x, y).width == pytest.approx(h, rel=1e-9)


def test_noise_makes_no_branches_and_the_width_stands():
    rng = np.random.default_rng(11)
    t = np.linspace(0.0, 120.0, 2049)
    x = triangle(t, 60.0, 50.0, 50.0)
    h = 20.0
    y = -25.0 * x + h * direction(x)
    xn = x + rng.normal(0.0, 0.02, x.size)  # a transducer's noise on the excitation
    yn = y + rng.normal(0.0, 3.0, y.size)
    assert [b.direction for b in branches(xn)] == [1, -1, 1, -1, 1]
    assert hysteresis_width(xn, yn).width == pytest.approx(h, rel=0.03)


def test_no_loop_gives_zero_and_a_branch_that_never_returns_gives_nan():
    x = np.concatenate([np.linspace(0, 10, 50), np.linspace(10, -10, 100), np.linspace(-10, 0, 50)])
    assert hysteresis_width(x, 3.0 * x).width == pytest.approx(0.0, abs=1e-12)
    one_way = np.linspace(-10.0, 10.0, 100)
    assert math.isnan(hysteresis_width(one_way, one_way).width)


# ---------------------------------------------------------------------------------------------- the real FMU
@pytest.fixture(scope="module")
def frictionless():
    """The example car's bounce and braking tests, no friction (the simulation)."""
    tests = {no: CreateKCTest(no) for no in ("2.1", "4.1")}
    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py")) as rig:
        return tests, {no: rig.run(t) for no, t in tests.items()}


def test_strut_friction_shows_as_its_closed_form_loop_in_the_pad_load(tmp_path, frictionless):
    """A strut with Coulomb friction F: at set-up the wheel's vertical load moves by F times the damper
    motion ratio MR (virtual work) either way, and the pad sees that through the tyre in series with the
    suspension: half-width = F * MR * ride rate / wheel rate. The frictionless simulation has none."""
    tests, simulated = frictionless
    friction = 150.0

    def strut_friction(data):
        data["front"]["strut"]["friction_N"] = friction

    test, sim = tests["4.1"], simulated["4.1"]
    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py"),
                          vehicle=vehicle_file(tmp_path, "strut_friction", strut_friction)) as rig:
        measured = measure(rig, test, sim, seed=5).result
    result = compare(measured, sim, test)
    for corner in ("FL", "FR"):
        value = {m: result.metric(m, corner).simulated for m in ("damper motion ratio", "ride rate", "wheel rate")}
        expected = friction * value["damper motion ratio"] * value["ride rate"] / value["wheel rate"]
        row = result.channel(f"{corner} Fz")
        assert row.hysteresis_measured == pytest.approx(expected, rel=0.02)
        assert row.hysteresis_simulated < 0.01 * expected
        # Averaging the branches takes the friction out of the rates.
        for metric in ("wheel rate", "ride rate"):
            assert result.metric(metric, corner).flag == "ok"
    for corner in ("RL", "RR"):  # the twist-beam rear has no strut
        assert result.channel(f"{corner} Fz").hysteresis_measured < 0.02 * expected


def test_bushing_friction_shows_in_the_braking_test(tmp_path, frictionless):
    """Friction in the front lower arm's rear bushing opens a loop in the wheel centre's fore-aft motion
    under a braking force; the branch-averaged compliances stay within their bands."""
    tests, simulated = frictionless
    test, sim = tests["2.1"], simulated["2.1"]

    def bushing_friction(data):
        bushing = data["front"]["bushings"]["lca_rear"]
        bushing["friction_N"] = 60.0
        bushing["friction_rate_N_per_mm"] = 3000.0

    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py"),
                          vehicle=vehicle_file(tmp_path, "bushing_friction", bushing_friction)) as rig:
        measured = measure(rig, test, sim, seed=6).result
    result = compare(measured, sim, test)
    for corner in ("FL", "FR"):
        row = result.channel(f"{corner} wheel centre x")
        assert row.hysteresis_measured > 0.03  # mm
        assert row.hysteresis_measured > 50 * row.hysteresis_simulated
    braking = [m for m in result.metrics if m.metric.startswith("braking")]
    assert braking and all(m.flag == "ok" for m in braking)
