"""Metrics of the standard tests (lateral, longitudinal, aligning torque, steering, pitch, single wheel
travel) on synthetic results with known answers, and one consistency check on the real FMU."""

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from kcengine import KCResult
from kcengine.analysis.metrics import (
    METRICS,
    aligning_torque_metrics,
    bounce_metrics,
    lateral_compliance_metrics,
    longitudinal_compliance_metrics,
    pitch_metrics,
    single_wheel_metrics,
    standard_metrics,
    steering_metrics,
    suite_metrics,
)
from kcengine.cli import main
from kcengine.results.formats.csv import write_csv

CORNERS = ("FL", "FR", "RL", "RR")
N_QUARTER = 250
EXAMPLE_VEHICLE = Path(__file__).resolve().parents[1] / "vehicles" / "compact_car.json"


def triangle(amplitude=1.0, cycles=1, n_quarter=N_QUARTER):
    """0 -> +A -> -A -> 0 per cycle with uniform steps."""
    up = np.linspace(0.0, amplitude, n_quarter + 1)
    down = np.linspace(amplitude, -amplitude, 2 * n_quarter + 1)[1:]
    back = np.linspace(-amplitude, 0.0, n_quarter + 1)[1:]
    one = np.concatenate([down, back, up[1:]])
    return np.concatenate([up, np.tile(one, cycles)[: 4 * n_quarter * cycles - n_quarter]])


def direction(x):
    return np.sign(np.gradient(x))


def make(values, phase, n, metadata=None, setup_offsets=None, extra_phase_samples=0):
    time = np.arange(n + extra_phase_samples) * 0.01
    return KCResult.from_channels(
        time, values, phases={phase: (0.0, time[n - 1])}, metadata=metadata, setup_offsets=setup_offsets
    )


def value(frame, metric, location):
    row = frame[(frame["metric"] == metric) & (frame["location"] == location)]
    assert len(row) == 1, (metric, location, frame)
    return float(row["value"].iloc[0])


# ------------------------------------------------------------------------------ compliance tests
@pytest.mark.parametrize("weights, case", [((1, 1, 1, 1), "in phase"), ((1, -1, 1, -1), "anti phase"),
                                           ((1, 0, 1, 0), "left wheels"), ((0, 1, 0, 1), "right wheels")])
def test_lateral_compliance_from_a_hysteresis_loop(weights, case):
    base = triangle(1.0)
    slopes = {"FL": (-0.03, 0.05, 0.3), "FR": (0.03, -0.05, 0.3), "RL": (0.15, -0.1, 2.5), "RR": (-0.15, 0.1, 2.5)}
    values = {}
    for c, w in zip(CORNERS, weights):
        fy = w * (1200.0 if c[0] == "F" else 800.0) * base  # N
        toe_k, camber_k, y_k = slopes[c]
        friction = 0.004 * direction(fy)  # the loading branch lies above, the unloading branch below
        values[f"{c} Fy"] = fy
        values[f"{c} toe"] = 0.1 + toe_k * fy / 1000 + friction
        values[f"{c} camber"] = -0.5 + camber_k * fy / 1000 + friction
        values[f"{c} wheel centre y"] = y_k * fy / 1000 + 10 * friction
        # contact point: half track 750 mm (F) / 740 mm (R) plus 1.5 x the wheel-centre motion
        values[f"{c} contact point y"] = (1 if c[1] == "L" else -1) * (750.0 if c[0] == "F" else 740.0) \
            + 1.5 * y_k * fy / 1000 + 10 * friction
    roll_centre = {"F": 100.0, "R": 40.0}  # mm: known answers of the in-phase case
    for axle, (left, right) in (("F", ("FL", "FR")), ("R", ("RL", "RR"))):
        total_kn = (values[f"{left} Fy"] + values[f"{right} Fy"]) / 1000
        half_track = 0.75 if axle == "F" else 0.74
        transfer = -roll_centre[axle] / half_track * total_kn  # Fz_left - Fz_right, N
        values[f"{left} Fz"] = 3500.0 + 0.5 * transfer
        values[f"{right} Fz"] = 3500.0 - 0.5 * transfer
    frame = lateral_compliance_metrics(make(values, "lateral", base.size))
    loaded = [c for c, w in zip(CORNERS, weights) if w]
    axles = ["F", "R"] if case == "in phase" else []
    assert sorted(set(frame["location"])) == sorted(loaded + axles)
    for c in loaded:
        toe_k, camber_k, y_k = slopes[c]
        assert value(frame, f"lateral force toe ({case})", c) == pytest.approx(toe_k, rel=1e-6)
        assert value(frame, f"lateral force camber ({case})", c) == pytest.approx(camber_k, rel=1e-6)
        assert value(frame, f"lateral compliance ({case})", c) == pytest.approx(y_k, rel=1e-6)
        assert value(frame, f"lateral compliance at contact patch ({case})", c) == pytest.approx(1.5 * y_k, rel=1e-6)
        assert value(frame, f"lateral stiffness ({case})", c) == pytest.approx(1000 / y_k, rel=1e-6)
        assert value(frame, f"lateral stiffness at contact patch ({case})", c) == pytest.approx(
            1000 / (1.5 * y_k), rel=1e-6)
    for axle in axles:
        assert value(frame, "force roll centre height", axle) == pytest.approx(roll_centre[axle], rel=1e-3)
    assert set(frame["unit"]) == {"deg/kN", "mm/kN", "N/mm"} | ({"mm"} if axles else set())


def test_the_first_transient_is_left_out_when_later_cycles_cover_the_window():
    fy = triangle(1000.0, cycles=2)
    toe = 0.02 * fy / 1000
    first = np.arange(fy.size) <= N_QUARTER
    toe_with_transient = toe + np.where(first, 0.01 * np.sin(np.pi * fy / 1000), 0.0)  # virgin loading bulges
    values = {"FL Fy": fy, "FL toe": toe_with_transient, "FL camber": toe, "FL wheel centre y": toe}
    frame = lateral_compliance_metrics(make(values, "lateral", fy.size))
    assert value(frame, "lateral force toe (left wheels)", "FL") == pytest.approx(0.02, rel=1e-9)


def test_compliance_metrics_are_nan_when_the_test_was_not_run():
    n = 101
    other = make({"FL Fy": np.zeros(n), "FL toe": np.zeros(n)}, "bounce", n)
    for frame in (lateral_compliance_metrics(other), longitudinal_compliance_metrics(other),
                  aligning_torque_metrics(other)):
        assert len(frame) and frame["value"].isna().all()
        assert set(frame["location"]) == set(CORNERS)
    for name in ("steering ratio", "Ackermann"):
        assert math.isnan(value(steering_metrics(other), name, "F"))
    assert math.isnan(value(pitch_metrics(other), "pitch stiffness", "total"))
    assert single_wheel_metrics(other)["value"].isna().all()


def test_braking_compliance_and_aligning_torque_toe():
    base = triangle(1.0)
    values = {}
    for c in CORNERS:
        fx = 1100.0 * base
        values[f"{c} Fx"] = fx
        values[f"{c} toe"] = -0.08 * fx / 1000 + 0.003 * direction(fx)
        values[f"{c} wheel centre x"] = 1.7 * fx / 1000 - 0.2 * direction(fx)
    frame = longitudinal_compliance_metrics(make(values, "braking", base.size))
    for c in CORNERS:
        assert value(frame, "braking force toe (in phase)", c) == pytest.approx(-0.08, rel=1e-6)
        assert value(frame, "braking compliance (in phase)", c) == pytest.approx(1.7, rel=1e-6)
        assert math.isnan(value(frame, "traction force toe (in phase)", c))  # traction not run
    values = {}
    for c, w in zip(CORNERS, (1, -1, 1, -1)):
        mz = w * 150.0 * base
        values[f"{c} Mz"] = mz
        values[f"{c} toe"] = w * 0.9 * mz / 1000 + 0.01 * direction(mz)
    frame = aligning_torque_metrics(make(values, "aligning", base.size))
    for c, w in zip(CORNERS, (1, -1, 1, -1)):
        assert value(frame, "aligning torque toe (anti phase)", c) == pytest.approx(w * 0.9, rel=1e-6)


def test_traction_compliance_uses_the_recorded_hub_force():
    base = triangle(1.0)
    hub = {c: 900.0 * base for c in CORNERS}  # N, SI like the FMU inputs
    values = {}
    for c in CORNERS:
        values[f"{c} toe"] = 0.05 * hub[c] / 1000 + 0.002 * direction(base)
        values[f"{c} wheel centre x"] = 0.9 * hub[c] / 1000
    r = make(values, "traction", base.size)
    r = KCResult(np.array(r.time), np.column_stack([r.get_channel(ch) for ch in r.channels]), list(r.channels),
                 phases=dict(r.phases), inputs={f"{c}.hub_Fx": hub[c] for c in CORNERS})
    frame = longitudinal_compliance_metrics(r)
    for c in CORNERS:
        assert value(frame, "traction force toe (in phase)", c) == pytest.approx(0.05, rel=1e-6)
        assert value(frame, "traction compliance (in phase)", c) == pytest.approx(0.9, rel=1e-6)
    # Without the inputs and without the test number to rebuild the schedule: NaN, not a crash.
    assert longitudinal_compliance_metrics(make(values, "traction", base.size))["value"].isna().all()


# ------------------------------------------------------------------------------ steering
WHEELBASE, TRACK = 2.55, 1.48


def _geometry_channels(n):
    values, offsets = {}, {}
    for c in CORNERS:
        values[f"{c} wheel centre x"] = np.zeros(n)
        values[f"{c} wheel centre y"] = np.zeros(n)
        offsets[f"{c} wheel centre x"] = 1000 * (WHEELBASE / 2 if c[0] == "F" else -WHEELBASE / 2)
        offsets[f"{c} wheel centre y"] = 1000 * (TRACK / 2 if c[1] == "L" else -TRACK / 2)
    return values, offsets


def _ideal_inner(outer_deg):
    o = np.radians(outer_deg)
    return np.degrees(np.arctan(WHEELBASE / (WHEELBASE / np.tan(o) - TRACK)))


@pytest.mark.parametrize("ackermann", [0.0, 100.0, 50.0])
def test_steering_ratio_and_ackermann(ackermann):
    hw = triangle(90.0)
    values, offsets = _geometry_channels(hw.size)
    outer = np.abs(hw) / 16.0
    with np.errstate(invalid="ignore", divide="ignore"):
        inner = np.where(outer > 0, outer + ackermann / 100 * (_ideal_inner(outer) - outer), 0.0)
    lash = 0.05 * direction(hw)
    values["handwheel angle"] = hw
    values["FL steer"] = np.where(hw >= 0, inner, -outer) + lash
    values["FR steer"] = np.where(hw >= 0, outer, -inner) + lash
    frame = steering_metrics(make(values, "steering", hw.size, setup_offsets=offsets), window_deg=(-10, 10))
    assert value(frame, "Ackermann", "F") == pytest.approx(ackermann, abs=0.5)
    if ackermann == 0.0:
        assert value(frame, "steering ratio", "F") == pytest.approx(16.0, rel=1e-6)


def test_ackermann_takes_the_geometry_from_the_setup_values_metadata():
    hw = triangle(90.0)
    outer = np.abs(hw) / 16.0
    with np.errstate(invalid="ignore", divide="ignore"):
        inner = np.where(outer > 0, _ideal_inner(outer), 0.0)
    values = {"handwheel angle": hw, "FL steer": np.where(hw >= 0, inner, -outer),
              "FR steer": np.where(hw >= 0, outer, -inner)}
    sv = {"fz": {c: 3000.0 for c in CORNERS},
          "wc_x": {c: WHEELBASE / 2 if c[0] == "F" else -WHEELBASE / 2 for c in CORNERS},
          "wc_y": {c: TRACK / 2 if c[1] == "L" else -TRACK / 2 for c in CORNERS}}
    frame = steering_metrics(make(values, "steering", hw.size, metadata={"setup_values": sv}))
    assert value(frame, "Ackermann", "F") == pytest.approx(100.0, abs=0.5)
    no_geometry = steering_metrics(make(values, "steering", hw.size))
    assert math.isnan(value(no_geometry, "Ackermann", "F"))
    assert value(no_geometry, "steering ratio", "F") > 0


# ------------------------------------------------------------------------------ pitch and single wheel
def test_pitch_stiffness_from_the_pad_loads():
    pitch = triangle(1.5)
    c_load = 600.0  # N/deg more on each front pad, less on each rear pad, for + pitch
    x = {"FL": 1275.0, "FR": 1275.0, "RL": -1275.0, "RR": -1275.0}
    values = {"table pitch": pitch}
    for c in CORNERS:
        s = 1.0 if c[0] == "F" else -1.0
        values[f"{c} Fz"] = 3000.0 + s * c_load * pitch + 40.0 * direction(pitch)
        values[f"{c} contact point x"] = np.full(pitch.size, x[c])
    frame = pitch_metrics(make(values, "pitch", pitch.size))
    assert value(frame, "pitch stiffness", "total") == pytest.approx(4 * 1.275 * c_load, rel=1e-6)


def test_single_wheel_rate_of_the_travelled_corner():
    travel = triangle(33.0)
    values = {
        "FL wheel travel": travel, "FL Fz": 3700 + 31.0 * travel + 60 * direction(travel),
        "FR wheel travel": np.zeros(travel.size), "FR Fz": np.full(travel.size, 3700.0),
        "RL wheel travel": 0.5 * travel, "RL Fz": 2400 + 5 * travel,
        "RR wheel travel": 0.5 * travel, "RR Fz": 2400 - 5 * travel,
    }
    frame = single_wheel_metrics(make(values, "single_wheel", travel.size))
    assert list(frame["location"]) == ["FL"]
    assert value(frame, "single wheel rate", "FL") == pytest.approx(31.0, rel=1e-6)


# ------------------------------------------------------------------------------ registry, dispatch, CLI
def test_every_new_metric_is_registered_with_location_and_sign():
    for info in METRICS.values():
        if info.sign:
            assert info.sign in info.description and info.location in ("corner", "axle", "total")
    for name in ("steering ratio", "Ackermann", "pitch stiffness", "single wheel rate",
                 "lateral force toe (in phase)", "lateral compliance (anti phase)",
                 "braking force toe (in phase)", "traction compliance (anti phase)",
                 "aligning torque toe (in phase)"):
        assert METRICS[name].sign


def test_standard_metrics_dispatch_on_test_number_and_phases():
    pitch = triangle(1.5)
    values = {"table pitch": pitch}
    for c in CORNERS:
        values[f"{c} Fz"] = 3000.0 + (1 if c[0] == "F" else -1) * 100 * pitch
        values[f"{c} contact point x"] = np.full(pitch.size, 1000.0 if c[0] == "F" else -1000.0)
    by_phase = make(values, "pitch", pitch.size)
    assert list(standard_metrics(by_phase)["metric"]) == ["pitch stiffness"]
    by_number = make(values, "pitch", pitch.size, metadata={"test_no": "6.2"})
    assert value(standard_metrics(by_number), "pitch stiffness", "total") == pytest.approx(400.0, rel=1e-6)
    wrong = make(values, "pitch", pitch.size, metadata={"test_no": "1.1"})  # says lateral: NaN rows
    assert standard_metrics(wrong)["value"].isna().all()
    setup_only = make({"FL Fz": np.zeros(5)}, "setup", 5)
    assert standard_metrics(setup_only).empty


def test_cli_metrics_prints_the_table(tmp_path, capsys):
    travel = triangle(33.0)
    values = {f"{c} wheel travel": (travel if c == "FL" else 0 * travel) for c in CORNERS}
    values |= {f"{c} Fz": 3000 + (31.0 * travel if c == "FL" else 0 * travel) for c in CORNERS}
    path = write_csv(make(values, "single_wheel", travel.size, metadata={"test_no": "8.1"}), tmp_path / "r.csv")
    assert main(["metrics", str(path)]) == 0
    out = capsys.readouterr().out
    assert "single wheel rate" in out and "31" in out and "N/mm" in out
    assert main(["metrics", str(tmp_path / "missing.csv")]) == 1
    assert "missing.csv" in capsys.readouterr().err


# ------------------------------------------------------------------------------ the real FMU
def test_in_phase_lateral_force_toe_matches_static_load_steps_on_the_fmu():
    """Test 1.1 through the engine against two small static pad-Fy steps (+-, in the test's load pattern,
    from the same restored set-up state) applied straight through the FMU (tests.fmu_harness).

    Power assist is switched off in both: with it on, the assist makes the toe response to a lateral
    force amplitude-dependent even for small loads (secant -0.024 deg/kN at +-19 N, -0.034 at +-374 N at
    FL), so a two-step difference and a fit over a window are then different quantities."""
    import kcengine
    from tests.conftest import require_built
    from tests.fmu_harness import FMU_PATH, FmuRun

    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    test = kcengine.CreateKCTest("1.1")
    test = test.replace(power_assist=False)
    with kcengine.VirtualKCTestRig(FMU_PATH) as rig:
        frame = standard_metrics(rig.run(test))

    fraction = 0.02  # of each corner's static load, as test 1.1's amplitude (0.3) scaled down
    with FmuRun(inputs={"power_assist": False}) as run:
        run.setup()
        run.step(**{f"{c}.pad_x_mode": 1 for c in CORNERS})  # test 1.1: pads held in x, free in y and yaw
        for _ in range(10):
            run.step()
        fz = {c: run.get(f"{c}.Fz_setup") for c in CORNERS}
        state, t, n = run.fmu.getFMUstate(), run.time, run.step_count
        toe, fy = {}, {}
        try:
            for sign in (1.0, -1.0):
                run.fmu.setFMUstate(state)
                run.time, run.step_count = t, n
                loads = {f"{c}.pad_Fy": sign * fraction * fz[c] for c in CORNERS}
                for _ in range(100):  # let the bushing damping die out
                    run.step(**loads)
                toe[sign] = {c: math.degrees(run.get(f"{c}.toe")) for c in CORNERS}
                fy[sign] = {c: run.get(f"{c}.Fy") / 1000 for c in CORNERS}
        finally:
            run.fmu.freeFMUstate(state)
    for c in CORNERS:
        expected = (toe[1.0][c] - toe[-1.0][c]) / (fy[1.0][c] - fy[-1.0][c])
        assert abs(expected) > 1e-3
        assert value(frame, "lateral force toe (in phase)", c) == pytest.approx(expected, rel=0.02), c


# ------------------------------------------------------------------------------ bounce geometry, suite table
GEOMETRY = {  # known answers per front / rear corner
    "spring MR": {"F": 0.92, "R": 0.78}, "damper MR": 0.95, "bump caster": 7.5,  # -, -, deg/m
    "roll centre q": {"F": 0.3, "R": 0.01},  # d(contact-point y outward)/d(travel)
    "recession": {"F": 0.025, "R": -0.06}, "spin": {"F": 0.008, "R": -0.004},  # mm/mm, deg/mm
    "ride rate": {"F": 23.0, "R": 16.0},  # N/mm
}
VEHICLE_DATA = {"mass": {"cog_z_mm": 540.0}, "front": {"unsprung_mass_kg": 38.0, "lca_mass_kg": 4.0},
                "rear": {"unsprung_mass_kg": 35.0}, "brakes": {"front_share": 0.7}, "driveline": {"front_share": 1.0}}


def _geometry_bounce():
    travel = triangle(30.0)  # mm, the same at every corner
    values: dict[str, np.ndarray] = {}
    offsets: dict[str, float] = {}
    for c in CORNERS:
        axle, outward = c[0], (1.0 if c[1] == "L" else -1.0)
        ride_rate = GEOMETRY["ride rate"][axle]
        values[f"{c} wheel travel"] = travel
        values[f"{c} Fz"] = 3500.0 + ride_rate * travel
        values["table z"] = -travel  # the body goes down as the wheels go up (rigid tyres)
        values[f"{c} spring length"] = 280.0 - GEOMETRY["spring MR"][axle] * travel
        values[f"{c} wheel centre x"] = GEOMETRY["recession"][axle] * travel
        values[f"{c} spin"] = GEOMETRY["spin"][axle] * travel
        values[f"{c} contact point y"] = outward * (750.0 + GEOMETRY["roll centre q"][axle] * travel)
        values[f"{c} wheel centre y"] = values[f"{c} wheel centre z"] = 0.0 * travel  # only their set-up offsets
        offsets |= {f"{c} Fz": 3500.0, f"{c} wheel centre z": 300.0,
                    f"{c} wheel centre x": 0.0 if axle == "F" else -2550.0, f"{c} wheel centre y": outward * 740.0}
        if axle == "F":
            values[f"{c} damper length"] = 466.0 - GEOMETRY["damper MR"] * travel
            values[f"{c} caster"] = 3.0 + GEOMETRY["bump caster"] / 1000 * travel
            values[f"{c} KPI"] = 11.0 + 0.01 * travel
            values[f"{c} scrub radius"] = 12.0 - 0.02 * travel
            values[f"{c} trail"] = 8.0 + 0.03 * travel
    return make(values, "bounce", travel.size, setup_offsets=offsets)


def test_bounce_geometry_metrics_recover_the_known_answers():
    frame = bounce_metrics(_geometry_bounce(), vehicle=VEHICLE_DATA)
    for c in CORNERS:
        axle = c[0]
        assert value(frame, "spring motion ratio", c) == pytest.approx(GEOMETRY["spring MR"][axle], rel=1e-9)
        ride_rate = GEOMETRY["ride rate"][axle]
        unsprung = 38.0 + 2.0 if axle == "F" else 35.0
        expected = math.sqrt(ride_rate * 1000 / (3500.0 / 9.80665 - unsprung)) / (2 * math.pi)
        assert value(frame, "ride frequency", c) == pytest.approx(expected, rel=1e-6)
        tan_braking = GEOMETRY["recession"][axle] - 300.0 * math.radians(GEOMETRY["spin"][axle])
        assert value(frame, "side-view angle, braking", c) == pytest.approx(math.degrees(math.atan(tan_braking)))
    for c in ("FL", "FR"):
        assert value(frame, "damper motion ratio", c) == pytest.approx(0.95, rel=1e-9)
        assert value(frame, "bump caster", c) == pytest.approx(7.5, rel=1e-9)
        for name, at_setup in (("caster", 3.0), ("KPI", 11.0), ("scrub radius", 12.0), ("trail", 8.0)):
            assert value(frame, name, c) == pytest.approx(at_setup, rel=1e-9)
    for c in ("RL", "RR"):  # no steering axis, no damper at the twist-beam rear: no rows
        assert frame[(frame["location"] == c) & frame["metric"].isin(["caster", "damper motion ratio"])].empty
    for axle in ("F", "R"):
        assert value(frame, "kinematic roll centre height", axle) == pytest.approx(
            GEOMETRY["roll centre q"][axle] * 750.0, rel=1e-9)
    lever = 2.55 / 0.54
    tan_f = GEOMETRY["recession"]["F"] - 300.0 * math.radians(GEOMETRY["spin"]["F"])
    tan_r = GEOMETRY["recession"]["R"] - 300.0 * math.radians(GEOMETRY["spin"]["R"])
    assert value(frame, "anti-dive", "F") == pytest.approx(100 * 0.7 * tan_f * lever, rel=1e-9)
    assert value(frame, "anti-lift", "R") == pytest.approx(-100 * 0.3 * tan_r * lever, rel=1e-9)
    assert value(frame, "anti-lift (drive)", "F") == pytest.approx(100 * GEOMETRY["recession"]["F"] * lever, rel=1e-9)
    assert value(frame, "anti-squat", "R") == 0.0  # the vehicle data: front-wheel drive
    rear_drive = bounce_metrics(_geometry_bounce(), vehicle=VEHICLE_DATA, drive_front=0.0)
    assert value(rear_drive, "anti-squat", "R") == pytest.approx(-100 * GEOMETRY["recession"]["R"] * lever, rel=1e-9)
    # Brake balance and driveline come from the vehicle data when not given.
    other = {**VEHICLE_DATA, "brakes": {"front_share": 0.6}, "driveline": {"front_share": 0.4}}
    mixed = bounce_metrics(_geometry_bounce(), vehicle=other)
    assert value(mixed, "anti-dive", "F") == pytest.approx(100 * 0.6 * tan_f * lever, rel=1e-9)
    assert value(mixed, "anti-lift", "R") == pytest.approx(-100 * 0.4 * tan_r * lever, rel=1e-9)
    assert value(mixed, "anti-squat", "R") == pytest.approx(-100 * 0.6 * GEOMETRY["recession"]["R"] * lever, rel=1e-9)
    assert set(frame["unit"]) >= {"-", "Hz", "deg", "deg/m", "mm", "%"}


def test_bounce_geometry_without_vehicle_data_gives_nan_for_what_needs_it():
    frame = bounce_metrics(_geometry_bounce())  # no vehicle and no file named in the metadata
    assert math.isnan(value(frame, "ride frequency", "FL")) and math.isnan(value(frame, "anti-dive", "F"))
    assert value(frame, "spring motion ratio", "FL") == pytest.approx(0.92)
    from kcengine import load_vehicle
    from tests.fmu_harness import VEHICLE

    loaded = bounce_metrics(_geometry_bounce(), vehicle=load_vehicle(VEHICLE))  # a Vehicle: its raw data
    expected = math.sqrt(23.0e3 / (3500.0 / 9.80665 - 40.0)) / (2 * math.pi)  # the example's masses
    assert value(loaded, "ride frequency", "FL") == pytest.approx(expected, rel=1e-6)


def test_rack_travel_per_turn_and_instantaneous_ratio():
    hw = triangle(120.0)
    mean = hw / 16.0 + 2e-6 * hw**3  # progressive: the ratio falls off centre
    values = {"handwheel angle": hw, "FL steer": mean, "FR steer": mean, "rack travel": -48.0 / 360.0 * hw}
    frame = steering_metrics(make(values, "steering", hw.size), ackermann_at_deg=60.0)
    assert value(frame, "rack travel per handwheel turn", "F") == pytest.approx(-48.0, rel=1e-9)
    # least-squares slope of the cubic over +-5 deg around 60: derivative plus a * 3 h^2 / 5
    local = 1 / 16.0 + 3 * 2e-6 * 60.0**2 + 2e-6 * 3 * 25.0 / 5
    assert value(frame, "instantaneous steering ratio", "F") == pytest.approx(1 / local, rel=1e-3)


def _suite_results():
    travel = triangle(33.0)
    values = {f"{c} wheel travel": (travel if c == "FL" else 0 * travel) for c in CORNERS}
    values |= {f"{c} Fz": 3000 + (31.0 * travel if c == "FL" else 0 * travel) for c in CORNERS}
    single = make(values, "single_wheel", travel.size, metadata={"test_no": "8.1"})
    pitch = triangle(1.5)
    values = {"table pitch": pitch}
    for c in CORNERS:
        values[f"{c} Fz"] = 3000.0 + (1 if c[0] == "F" else -1) * 100 * pitch
        values[f"{c} contact point x"] = np.full(pitch.size, 1000.0 if c[0] == "F" else -1000.0)
    return single, make(values, "pitch", pitch.size, metadata={"test_no": "6.1"})


def test_suite_metrics_concatenates_with_a_test_column():
    single, pitch = _suite_results()
    frame = suite_metrics([single, pitch])
    assert list(frame.columns) == ["test", "metric", "location", "value", "unit", "description"]
    assert list(dict.fromkeys(frame["test"])) == ["8.1", "6.1"]
    assert frame[frame["test"] == "8.1"]["value"].iloc[0] == pytest.approx(31.0, rel=1e-6)
    assert frame[frame["test"] == "6.1"]["value"].iloc[0] == pytest.approx(400.0, rel=1e-6)
    keyed = suite_metrics({"a": single})
    assert set(keyed["test"]) == {"a"}
    assert suite_metrics([]).empty


def test_cli_metrics_takes_several_files_into_one_table(tmp_path, capsys):
    single, pitch = _suite_results()
    paths = [write_csv(single, tmp_path / "single.csv"), write_csv(pitch, tmp_path / "pitch.csv")]
    out = tmp_path / "suite.csv"
    assert main(["metrics", *map(str, paths), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "single wheel rate" in printed and "pitch stiffness" in printed and "8.1" in printed
    table = pd.read_csv(out, dtype={"test": str})
    assert list(table["test"]) == ["8.1", "6.1"] and list(table["metric"]) == ["single wheel rate", "pitch stiffness"]


def test_the_load_case_reads_the_first_extreme_not_a_round_off_larger_later_one():
    """Both wheels +A then -A, the right wheel's -A larger by round-off: still in phase (3.1)."""
    from kcengine.analysis.metrics import _first_extremes, _load_case

    wave = np.concatenate([np.linspace(0, 150, 50), np.linspace(150, -150, 100), np.linspace(-150, 0, 50)])
    right = wave.copy()
    right[np.argmin(right)] = -150.00000000000003
    peaks = _first_extremes({"FL": wave, "FR": right, "RL": wave, "RR": right})
    assert peaks == {"FL": 150.0, "FR": 150.0, "RL": 150.0, "RR": 150.0}
    assert _load_case(peaks) == "in phase"
    assert _load_case(_first_extremes({"FL": wave, "FR": -wave, "RL": wave, "RR": -wave})) == "anti phase"


def test_vehicle_metrics_read_the_result_s_snapshot_and_no_file(tmp_path):
    """The vehicle data come from the result alone (metadata ``vehicle_data``): a result that names a
    vehicle file and an FMU but carries no snapshot gives NaN (nothing is read, no other car's data
    is used); with the snapshot the metrics are there even though the named file does not exist."""
    from tests.fmu_harness import FMU_PATH

    result = _geometry_bounce()
    result.metadata.update({"vehicle_file": str(tmp_path / "moved_away.json"), "fmu": str(FMU_PATH)})
    frame = bounce_metrics(result)
    assert math.isnan(value(frame, "ride frequency", "FL")) and math.isnan(value(frame, "anti-dive", "F"))
    result.metadata["vehicle_file"] = "(FMU resources/vehicle.json)"
    assert math.isnan(value(bounce_metrics(result), "ride frequency", "FL"))  # the FMU archive is not read
    result.metadata["vehicle_data"] = json.loads(EXAMPLE_VEHICLE.read_text(encoding="utf-8"))
    assert math.isfinite(value(bounce_metrics(result), "ride frequency", "FL"))


def test_brake_balance_and_driveline_are_optional(tmp_path):
    """Left out of the vehicle file, the FMU and load_vehicle take the file and the anti metrics are NaN."""
    from kcengine import load_vehicle
    from tests.fmu_harness import FmuRun, temp_vehicle

    path = temp_vehicle(drop=["brakes", "driveline"])
    vehicle = load_vehicle(path)
    with FmuRun(vehicle_file=path) as run:
        run.setup()
    frame = bounce_metrics(_geometry_bounce(), vehicle=vehicle)
    assert math.isnan(value(frame, "anti-dive", "F")) and math.isnan(value(frame, "anti-squat", "R"))
    assert math.isfinite(value(frame, "ride frequency", "FL"))
