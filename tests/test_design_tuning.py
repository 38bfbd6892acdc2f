"""The tuner (kcengine.design.tuning) on the real FMU: it recovers hidden parameters from synthetic
measurements of the compliant car (two hardpoint coordinates, a bushing rate, a friction level, from
the channels' time histories, loops included), within 1 % without noise and within its own reported
intervals with noise; it names what the data cannot pin down, checked against closed forms."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from kcengine.design import ChannelFit, DesignParameter, MetricTarget, identifiability, tune, vehicle_with
from kcengine.results.result import KCResult
from kcengine.run.rig import VirtualKCTestRig, run_test
from kcengine.spec import default_workbook
from kcengine.spec.workbook import read_tests
from kcengine.vehicle import load_vehicle
from tests.conftest import FMU_PATH, require_built

CAR = Path(__file__).resolve().parents[1] / "vehicles" / "compact_car.json"
FRICTION = "front.bushings.lca_front.friction_N"
HIDDEN = {"front.hardpoints.tierod_outer.z": 304.0, "front.hardpoints.lca_outer.z": 156.0,
          "front.bushings.lca_rear.radial_N_per_mm": 1500.0, FRICTION: 45.0}
PARAMS = [DesignParameter("front.hardpoints.tierod_outer.z", 290.0, 310.0),
          DesignParameter("front.hardpoints.lca_outer.z", 150.0, 170.0),
          DesignParameter("front.bushings.lca_rear.radial_N_per_mm", 600.0, 3000.0, "log"),
          DesignParameter(FRICTION, 10.0, 100.0)]
CHANNELS = {"4.1": ("FL toe", "FL camber"), "1.1": ("FL toe", "FL camber", "FL wheel centre y")}


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    """The base car (the example with Dahl friction in the LCA front bushing, 30 N), the hidden car, and
    the hidden car's bounce and lateral-compliance results as the measurements."""
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    folder = tmp_path_factory.mktemp("tune")
    base = vehicle_with(load_vehicle(CAR), {FRICTION: 30.0, "front.bushings.lca_front.friction_rate_N_per_mm": 1000.0},
                        folder)
    truth = vehicle_with(base, HIDDEN, folder)
    tests = read_tests(default_workbook())
    with VirtualKCTestRig(FMU_PATH, vehicle=truth) as rig:
        measured = {no: run_test(rig, tests[no]) for no in CHANNELS}
    return base, tests, measured


def _fits(tests, measured, every=10):
    return [ChannelFit(tests[no], measured[no], CHANNELS[no], every=every) for no in CHANNELS]


def test_the_tuner_recovers_hidden_parameters_without_noise_to_one_percent(synthetic, tmp_path):
    base, tests, measured = synthetic
    loops = measured["1.1"].get_channel("FL wheel centre y")
    assert np.ptp(loops) > 0  # the lateral test's loops are in the data the fit sees
    seen = []
    found = tune(PARAMS, base, fits=_fits(tests, measured), fmu_path=FMU_PATH, jobs=2,  # the Jacobian in 2 workers
                 progress=lambda n, cost: seen.append(cost))
    for p in PARAMS:
        assert found.values[p.key] == pytest.approx(HIDDEN[p.key], rel=0.01), (p.key, found.table())
        assert found.start[p.key] != pytest.approx(HIDDEN[p.key], rel=0.01)  # it had to move
    assert found.unidentifiable == [] and seen[-1] < 1e-6 * seen[0]
    assert (found.residuals["fitted"] < 0.01 * found.residuals["start"]).all()
    saved = found.save_vehicle(tmp_path / "tuned.json")
    data = json.loads(saved.read_text())
    assert data["front"]["hardpoints"]["tierod_outer"][2] == pytest.approx(304.0, rel=0.01)
    assert data["source"].startswith("tuned: ") and Path(base.path).exists()
    with pytest.raises(Exception, match="base vehicle's own file"):
        found.save_vehicle(base.path)


def test_with_noise_the_hidden_values_lie_within_the_reported_intervals(synthetic):
    """Gaussian noise on the measured channels (a tenth of a per cent of each channel's range, as a rig's
    sensors): the fit moves off the hidden values, by no more than its 95 % intervals say."""
    base, tests, measured = synthetic
    rng = np.random.default_rng(11)
    noisy = {}
    for no, result in measured.items():
        data = result.data.copy()
        for name in CHANNELS[no]:
            j = [c.name for c in result.channels].index(name)
            data[:, j] += rng.normal(0.0, 0.002 * np.ptp(data[:, j]), len(data))
        noisy[no] = KCResult(result.time, data, result.channels, metadata=dict(result.metadata),
                             phases=dict(result.phases))
    start = {k: v * 1.02 for k, v in HIDDEN.items()}
    found = tune(PARAMS, base, fits=_fits(tests, noisy, every=3), start=start, fmu_path=FMU_PATH, jobs=1)
    for p in PARAMS:
        lower, upper = found.interval[p.key]
        assert lower <= HIDDEN[p.key] <= upper, (p.key, found.table())
        assert found.sigma[p.key] > 0
    assert np.allclose(np.diag(found.correlation), 1.0)


def test_a_parameter_the_test_does_not_feel_is_named_unidentifiable(synthetic):
    """Fitting the bounce's wheel rate with the spring and the front anti-roll bar: in parallel bounce the
    bar does not twist, so nothing pins it down; the spring rate is found."""
    base, tests, _ = synthetic
    spring, bar = "front.spring.rate_N_per_mm", "front.anti_roll_bar.torsional_rate_Nm_per_deg"
    with VirtualKCTestRig(FMU_PATH, vehicle=vehicle_with(base, {spring: 31.0}, Path(base.path).parent)) as rig:
        from kcengine.analysis.metrics import standard_metrics

        frame = standard_metrics(run_test(rig, tests["4.1"]))
    wanted = float(frame[(frame.metric == "wheel rate") & (frame.location == "FL")].value.iloc[0])
    found = tune([DesignParameter(spring, 20.0, 40.0), DesignParameter(bar, 5.0, 30.0)], base,
                 targets=[MetricTarget(tests["4.1"], "wheel rate", "FL", wanted, tolerance=0.01)],
                 fmu_path=FMU_PATH)
    assert found.values[spring] == pytest.approx(31.0, rel=0.01)
    assert len(found.unidentifiable) == 1 and bar in found.unidentifiable[0] and spring not in found.unidentifiable[0]


def test_identifiability_names_a_pair_that_acts_only_through_its_sum():
    """r = A (a + b) + C c: the direction a - b leaves r unchanged; with c unfelt too, both are named."""
    params = [DesignParameter("front.spring.rate_N_per_mm", 1, 2), DesignParameter("front.tyre.vertical_rate_N_per_mm", 1, 2),
              DesignParameter("front.anti_roll_bar.torsional_rate_Nm_per_deg", 1, 2)]
    rng = np.random.default_rng(3)
    a = rng.normal(size=40)
    c = rng.normal(size=40)
    s, named = identifiability(np.column_stack([a, a, c]), params)
    assert len(named) == 1 and "+0.707 front.spring.rate_N_per_mm -0.707 front.tyre.vertical_rate_N_per_mm" in named[0]
    s, named = identifiability(np.column_stack([a, a, 0 * c]), params)
    assert len(named) == 2 and any(n.startswith("+1.000 front.anti_roll_bar") for n in named)
    s, named = identifiability(np.column_stack([a, c, a + c]), params)
    assert len(named) == 1 and named[0].count("front.") == 3  # a + c - (a + c): all three


def test_a_measurement_that_starts_later_is_lined_up_and_fitted(synthetic):
    """A rig's file starts when the rig did: the measurement's clock 3.7 s ahead of the simulation's.
    ``aligned`` finds the shift from the test's excitation, and the fit still recovers the values."""
    from kcengine.design import aligned

    base, tests, measured = synthetic
    late = {no: KCResult(r.time + 3.7, r.data, r.channels, metadata=dict(r.metadata), phases=dict(r.phases))
            for no, r in measured.items()}
    with VirtualKCTestRig(FMU_PATH, vehicle=base) as rig:
        fits = [aligned(f, run_test(rig, f.test)) for f in _fits(tests, late)]
    assert [f.shift for f in fits] == pytest.approx([3.7, 3.7], abs=0.02)
    found = tune(PARAMS, base, fits=fits, start={k: v * 1.01 for k, v in HIDDEN.items()}, fmu_path=FMU_PATH, jobs=2)
    for p in PARAMS:
        assert found.values[p.key] == pytest.approx(HIDDEN[p.key], rel=0.01), (p.key, found.table())


def test_kcrig_tune_fits_a_result_file_and_writes_the_tuned_car(synthetic, tmp_path, capsys):
    from kcengine.cli import main

    base, tests, measured = synthetic
    bounce = tmp_path / "bounce.csv"
    measured["4.1"].save(bounce)
    out = tmp_path / "tuned.json"
    code = main(["tune", str(default_workbook()), "--vehicle", str(base.path), "--fmu", str(FMU_PATH),
                 "--param", "front.hardpoints.tierod_outer.z=290:310", "--fit", f"4.1={bounce}",
                 "--channels", "FL toe", "FR toe", "-o", str(out)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    tuned = load_vehicle(out)
    assert tuned.values["front.hardpoints.tierod_outer"][2] == pytest.approx(304.0, rel=0.01)
    assert "front.hardpoints.tierod_outer.z" in captured.out and "runs of the car" in captured.err


def test_the_tuned_car_never_replaces_a_file_that_is_not_a_vehicle_file(synthetic, tmp_path):
    """The review's case: a Tune sheet naming the workbook (or a measurement, or the base) as its output
    file. check_output refuses it before any run, and save_vehicle again at the end."""
    from kcengine.design import check_output

    base, tests, measured = synthetic
    book = tmp_path / "book.xlsx"
    book.write_bytes(b"PK\x03\x04 a workbook")
    for path, words in ((book, "expected a .json file"), (Path(base.path), "base vehicle's own file"),
                        (tmp_path / "no folder" / "car.json", "does not exist")):
        with pytest.raises(Exception, match=words):
            check_output(path, base)
    notes = tmp_path / "notes.json"
    notes.write_text('{"my": "notes"}')
    with pytest.raises(Exception, match="not a vehicle file; refusing to replace it"):
        check_output(notes, base)
    measurement = tmp_path / "bounce.json"
    with pytest.raises(Exception, match="a file the run reads or writes"):
        check_output(measurement, base, protect=[measurement])
    earlier = vehicle_with(base, {"front.spring.rate_N_per_mm": 30.0}, tmp_path)  # a tuned car of an earlier fit
    check_output(earlier.path, base)
    assert notes.read_text() == '{"my": "notes"}' and book.read_bytes() == b"PK\x03\x04 a workbook"


def test_as_many_targets_as_parameters_give_an_interval_in_their_tolerances(synthetic):
    """One target, one parameter: no residual degrees of freedom, so the interval is how far the
    parameter moves the metric by its tolerance (s = 1), not a zero width from an exact fit."""
    base, tests, _ = synthetic
    spring = "front.spring.rate_N_per_mm"
    with VirtualKCTestRig(FMU_PATH, vehicle=base) as rig:
        from kcengine.analysis.metrics import standard_metrics

        frame = standard_metrics(run_test(rig, tests["4.1"]))
    rate = float(frame[(frame.metric == "wheel rate") & (frame.location == "FL")].value.iloc[0])
    found = tune([DesignParameter(spring, 20.0, 40.0)], base,
                 targets=[MetricTarget(tests["4.1"], "wheel rate", "FL", rate * 1.1, tolerance=0.1)], fmu_path=FMU_PATH)
    lower, upper = found.interval[spring]
    # d(wheel rate)/d(spring rate) is about MR^2 (~0.9): +-1.96 tolerances of wheel rate ~ +-0.2 N/mm of spring
    assert 0.05 < (upper - lower) / 2 < 1.0, found.table()
    with pytest.raises(Exception, match="no K&C metric 'wheel rates'"):
        tune([DesignParameter(spring, 20.0, 40.0)], base,
             targets=[MetricTarget(tests["4.1"], "wheel rates", "FL", 20.0)], fmu_path=FMU_PATH)
