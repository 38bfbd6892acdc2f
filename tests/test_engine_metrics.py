"""Metrics on synthetic signals with known answers."""

import math

import numpy as np
import pytest

from kcengine import KCResult
from kcengine.analysis.metrics import METRICS, bounce_metrics, linear_gradient, roll_metrics


def triangle(n_quarter=250, amplitude=1.0):
    """0 -> +A -> -A -> 0 with uniform steps."""
    up = np.linspace(0.0, amplitude, n_quarter + 1)
    down = np.linspace(amplitude, -amplitude, 2 * n_quarter + 1)[1:]
    back = np.linspace(-amplitude, 0.0, n_quarter + 1)[1:]
    return np.concatenate([up, down, back])


# ---------------------------------------------------------------------- linear_gradient
def test_straight_line():
    x = np.linspace(-3, 3, 61)
    fit = linear_gradient(x, 2.5 * x - 1.0)
    assert fit.slope == pytest.approx(2.5) and fit.intercept == pytest.approx(-1.0)


def test_hysteresis_loop_is_averaged_before_the_fit():
    x = triangle(amplitude=50.0)
    direction = np.sign(np.gradient(x))
    y = 0.04 * x + 3.0 + 0.7 * direction  # up branch +0.7, down branch -0.7
    fit = linear_gradient(x, y, window=(-20, 20))
    assert fit.slope == pytest.approx(0.04, rel=1e-9) and fit.intercept == pytest.approx(3.0, abs=1e-9)


def test_up_and_down_weigh_equally_whatever_their_sample_counts():
    up = np.linspace(-10, 10, 1001)
    down = np.linspace(10, -10, 21)[1:]
    x = np.concatenate([up, down])
    y = np.concatenate([2 * up + 1.0, 2 * down - 1.0])
    fit = linear_gradient(x, y, window=(-8, 8))  # away from the jump at the turning point
    assert fit.intercept == pytest.approx(0.0, abs=1e-9) and fit.slope == pytest.approx(2.0)


def test_window_excludes_nonlinear_ends_and_x0_moves_the_intercept():
    x = triangle(amplitude=60.0)
    y = 0.5 * x + np.where(np.abs(x) > 25, 0.01 * np.sign(x) * (np.abs(x) - 25) ** 3, 0.0)
    fit = linear_gradient(x, y, window=(-20, 20))
    assert fit.slope == pytest.approx(0.5, rel=1e-9)
    assert linear_gradient(x, 0.5 * x, window=(-20, 20), x0=10.0).intercept == pytest.approx(5.0)
    assert abs(linear_gradient(x, y).slope - 0.5) > 0.1  # without the window the ends bend it


def test_noise_and_flat_samples():
    rng = np.random.default_rng(1)
    x = np.concatenate([[0, 0, 0], triangle(amplitude=30.0)])
    y = -3.0 * x + rng.normal(0, 0.01, x.size)
    assert linear_gradient(x, y, window=(-20, 20)).slope == pytest.approx(-3.0, abs=1e-3)


@pytest.mark.parametrize(
    ("x", "y", "window"),
    [
        ([], [], None),
        ([1.0], [2.0], None),
        ([0, 0, 0], [1, 2, 3], None),
        ([0, 1, 2], [0, 1, 2], (10, 20)),
        ([0, 1, np.nan], [0, np.nan, 2], None),
    ],
)
def test_not_enough_data_gives_nan(x, y, window):
    fit = linear_gradient(x, y, window)
    assert math.isnan(fit.slope) and math.isnan(fit.intercept) and fit.n_points == 0


def test_length_mismatch_is_an_error():
    with pytest.raises(ValueError):
        linear_gradient([0, 1], [0, 1, 2])


# ---------------------------------------------------------------------- bounce metrics
CORNER_COEFFS = {  # corner: (bump steer deg/m, bump camber deg/m, wheel rate N/mm, ride rate N/mm)
    "FL": (-4.0, -20.0, 25.0, 22.0),
    "FR": (-4.5, -21.0, 26.0, 23.0),
    "RL": (2.0, 1.0, 18.0, 16.0),
    "RR": (2.5, 1.5, 19.0, 17.0),
}


def synthetic_bounce():
    table_z = triangle(amplitude=50.0)  # mm
    setup = np.zeros(10)
    z = np.concatenate([setup, table_z])
    t = np.arange(z.size) * 0.01
    values = {"table z": z}
    for c, (steer, camber, wheel_rate, ride_rate) in CORNER_COEFFS.items():
        fz = 3500.0 - ride_rate * z  # body up -> load down
        travel = (fz - 3500.0) / wheel_rate  # bump + when the load rises
        hysteresis = 0.02 * np.sign(np.gradient(travel))
        values[f"{c} wheel travel"] = travel
        values[f"{c} Fz"] = fz
        values[f"{c} toe"] = 0.1 + steer / 1000.0 * travel + hysteresis
        values[f"{c} camber"] = -0.5 + camber / 1000.0 * travel
        values[f"{c} wheel centre x"] = RECESSION * travel / 1000.0  # mm per m of travel
        values[f"{c} wheel centre y"] = (1.0 if c.endswith("L") else -1.0) * TRACK_CHANGE * travel / 1000.0
    return KCResult.from_channels(t, values, phases={"setup": (0.0, 0.09), "bounce": (0.09, t[-1])})


RECESSION, TRACK_CHANGE = -12.5, 7.25  # mm/m: known answers


def test_bounce_metrics_recover_the_known_gradients():
    frame = bounce_metrics(synthetic_bounce())
    assert list(frame.columns) == ["metric", "location", "value", "unit", "description"]
    got = {(row.metric, row.location): row.value for row in frame.itertuples()}
    for c, expected in CORNER_COEFFS.items():
        for name, value in zip(("bump steer", "bump camber", "wheel rate", "ride rate"), expected):
            assert got[(name, c)] == pytest.approx(value, rel=1e-6), (name, c)
        assert got[("recession", c)] == pytest.approx(RECESSION, rel=1e-9)
        assert got[("track change", c)] == pytest.approx(TRACK_CHANGE, rel=1e-9)  # + outward on both sides
    units = dict(zip(frame.metric, frame.unit))
    assert {k: units[k] for k in ("bump steer", "bump camber", "recession", "track change", "wheel rate",
                                  "ride rate")} == {"bump steer": "deg/m", "bump camber": "deg/m",
                                                    "recession": "mm/m", "track change": "mm/m",
                                                    "wheel rate": "N/mm", "ride rate": "N/mm"}
    # 6 x 4 corner rows as before; 10 geometry rows per front corner, 4 per rear corner; 6 axle rows.
    assert len(frame) == 24 + 2 * 10 + 2 * 4 + 6


def test_bounce_metrics_without_the_phase_are_nan():
    result = synthetic_bounce()
    frame = bounce_metrics(result, phase="not run")
    assert frame["value"].isna().all() and len(frame) == 24 + 2 * 10 + 2 * 4 + 6


# ---------------------------------------------------------------------- roll metrics
def synthetic_roll(k_front=800.0, k_rear=500.0, with_contact_point=True):
    roll = np.concatenate([np.zeros(10), triangle(amplitude=3.0)])  # deg
    t = np.arange(roll.size) * 0.01
    values = {"table roll": roll}
    for (left, right), k, y in ((("FL", "FR"), k_front, 0.74), (("RL", "RR"), k_rear, 0.73)):
        delta = k * roll / (2 * y)  # left side up -> left load down
        hysteresis = 1.0 * np.sign(np.gradient(roll))
        for corner, sign, fz0 in ((left, 1.0, 3700.0), (right, -1.0, 3650.0)):
            values[f"{corner} Fz"] = fz0 - sign * delta + hysteresis
            y_mm = sign * y * 1000.0
            if with_contact_point:
                values[f"{corner} contact point y"] = np.full(roll.size, y_mm)
            else:
                values[f"{corner} wheel centre y"] = np.full(roll.size, 0.3)
                values[f"{corner} wheel centre y setup"] = np.full(roll.size, y_mm - 0.3)
            values[f"{corner} toe"] = 0.1 + ROLL_STEER * roll
            values[f"{corner} camber"] = -0.5 + sign * ROLL_CAMBER * roll
    return KCResult.from_channels(t, values, phases={"roll": (0.1, t[-1])})


ROLL_STEER, ROLL_CAMBER = 0.021, 0.35  # deg/deg: known answers


def test_roll_steer_and_roll_camber_recover_the_known_gradients():
    frame = roll_metrics(synthetic_roll())
    got = {(row.metric, row.location): row.value for row in frame.itertuples()}
    for c in ("FL", "FR", "RL", "RR"):
        assert got[("roll steer", c)] == pytest.approx(ROLL_STEER, rel=1e-9)
        sign = 1.0 if c.endswith("L") else -1.0
        assert got[("roll camber", c)] == pytest.approx(sign * ROLL_CAMBER, rel=1e-9)


@pytest.mark.parametrize("with_contact_point", [True, False])
def test_roll_metrics_recover_the_known_stiffness(with_contact_point):
    frame = roll_metrics(synthetic_roll(with_contact_point=with_contact_point))
    got = {(row.metric, row.location): row.value for row in frame.itertuples()}
    # static load asymmetry (3700 vs 3650 N) adds a constant moment, not a gradient
    tol = 1e-6 if with_contact_point else 1e-3
    assert got[("roll stiffness", "F")] == pytest.approx(800.0, rel=tol)
    assert got[("roll stiffness", "R")] == pytest.approx(500.0, rel=tol)
    assert got[("roll stiffness", "total")] == pytest.approx(1300.0, rel=tol)
    assert got[("roll stiffness distribution", "F")] == pytest.approx(100 * 800 / 1300, rel=tol)
    assert frame.loc[frame.metric == "roll stiffness", "unit"].unique().tolist() == ["N.m/deg"]


def test_roll_metrics_without_the_phase_are_nan():
    frame = roll_metrics(synthetic_roll(), phase="not run")
    assert frame["value"].isna().all()


def test_every_metric_is_registered_with_unit_and_description():
    for info in METRICS.values():
        assert (
            info.unit and info.description and "+" in info.description or info.name.endswith("distribution")
        )


def test_roll_moment_includes_pad_mx():
    base = synthetic_roll(k_front=800.0, k_rear=500.0)
    values = {ch.name: base.get_channel(ch.number) for ch in base.channels}
    roll = values["table roll"]
    values["FL Mx"] = -50.0 * roll  # an extra restoring pad moment of 50 N.m/deg on the front axle
    result = KCResult.from_channels(base.time, values, phases=base.phases)
    frame = roll_metrics(result)
    front = frame[(frame.metric == "roll stiffness") & (frame.location == "F")]["value"].item()
    assert front == pytest.approx(850.0, rel=1e-6)
