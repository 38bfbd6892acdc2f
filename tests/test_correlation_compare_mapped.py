"""Comparison of measurements read through a channel map (SPMM-named CSV files of the unperturbed car):
the metrics that need set-up values (wheelbase and track, wheel-centre heights, the static pad loads) or
the contact point, which a mapped file does not carry, get them from the measured view the alignment
makes, and say so in its notes.

What the SPMM map cannot give is the only n/a: the spring and damper lengths (motion ratios), which it
does not map."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kcengine import CreateKCTest, KCResult, VirtualKCTestRig
from kcengine.analysis.metrics import bounce_metrics, lateral_compliance_metrics
from kcengine.analysis.plot_set import quantity
from kcengine.correlation import read_measurement, spmm_map_path
from kcengine.correlation.compare import compare
from kcengine.errors import KcrigError
from kcengine.report.content import compared_test
from tests.conftest import FMU_PATH, require_built
from tests.correlation_measure import measure, write_spmm

NOT_MAPPED = {"spring motion ratio", "damper motion ratio"}
"""The metrics of channels the SPMM map leaves out (spring and damper length): n/a on the measured side."""


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("mapped")
    out = {}
    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py")) as rig:
        for no in ("1.1", "4.1", "5.1", "6.1"):
            test = CreateKCTest(no)
            simulated = rig.run(test)
            made = measure(rig, test, simulated, seed=1)
            out[no] = (test, simulated, made, write_spmm(made, folder, f"m_{no}")["csv"])
    return out


@pytest.mark.parametrize("no", ["1.1", "4.1", "5.1", "6.1"])
def test_a_mapped_measurement_of_the_car_itself_is_compared_whole(runs, no):
    test, simulated, _, path = runs[no]
    measured = read_measurement(path)
    assert measured.result.setup_offsets == {}  # a mapped CSV: no set-up value of any channel
    c = compare(measured.result, simulated, test)
    missing = {m.metric for m in c.metrics if m.flag == "n/a" and math.isfinite(m.simulated)}
    assert missing <= NOT_MAPPED, missing
    assert c.out_of_band == ()
    assert any("from the simulation's set-up" in note for note in c.alignment.notes)


def test_the_bounce_metrics_that_need_set_up_values_are_the_measured_ones(runs):
    """4.1: ride frequency (static pad load), side-view braking angle (wheel-centre height), anti-dive and
    anti-lift (wheelbase), roll-centre height (contact point) all come out, close to the simulation's."""
    test, simulated, made, path = runs["4.1"]
    c = compare(read_measurement(path).result, simulated, test)
    for metric in ("ride frequency", "side-view angle, braking", "anti-dive", "anti-lift",
                   "kinematic roll centre height"):
        rows = [m for m in c.metrics if m.metric == metric]
        assert rows and all(m.flag == "ok" and math.isfinite(m.measured) for m in rows), metric
    view = c.alignment.measured
    for corner in ("FL", "FR", "RL", "RR"):  # the CSV's absolute load, at set-up: the rig's static load
        assert view.setup_offset(f"{corner} Fz") == pytest.approx(made.raw.setup_offset(f"{corner} Fz"), abs=10.0)
    assert any("set-up pad Fz of the measurement" in note for note in c.alignment.notes)


def _without(result: KCResult, words: str, *, keep_metadata: bool = True) -> KCResult:
    keep = {ch.number: result.get_channel(ch.number) for ch in result.channels if words not in ch.name}
    return KCResult.from_channels(result.time, keep, setup_offsets=dict(result.setup_offsets), phases=result.phases,
                                  metadata=dict(result.metadata) if keep_metadata else {})


def test_the_contact_point_formed_from_the_wheel_centre_is_the_fmus(runs):
    """Without contact-point channels the metrics take the wheel's lowest point: the wheel centre less the
    camber lever at the tyre's radius, what the FMU records as the contact point (to round-off)."""
    _, simulated, _, _ = runs["4.1"]
    full, bare = bounce_metrics(simulated), bounce_metrics(_without(simulated, "contact point"))
    rows = full["metric"] == "kinematic roll centre height"
    np.testing.assert_allclose(bare["value"][rows], full["value"][rows], rtol=1e-4, atol=0.01)  # mm
    _, lateral, _, _ = runs["1.1"]
    full, bare = lateral_compliance_metrics(lateral), lateral_compliance_metrics(_without(lateral, "contact point"))
    rows = full["metric"].str.contains("contact patch|force roll centre")
    assert rows.sum() >= 8 and np.isfinite(full["value"][rows]).all()
    np.testing.assert_allclose(bare["value"][rows], full["value"][rows], rtol=1e-3)


def test_a_channel_the_metrics_cannot_do_without_names_the_side_and_file(runs, tmp_path):
    """5.1 with a map that leaves out the wheel-centre y: no contact point can be formed for the roll moment."""
    test, simulated, _, path = runs["5.1"]
    cmap = tmp_path / "map.csv"
    lines = spmm_map_path().read_text(encoding="utf-8").splitlines()
    cmap.write_text("\n".join(line for line in lines if "wheel centre y," not in line) + "\n", encoding="utf-8")
    measured = read_measurement(path, cmap)
    with pytest.raises(KcrigError) as info:
        compare(measured.result, simulated, test)
    text = str(info.value)
    assert "measured result" in text and str(path) in text and "wheel centre y" in text


def test_a_traction_tests_overlays_have_measured_lines(tmp_path):
    """2.5 (hub Fx): the rig records no hub load; the measured view carries the commanded one (the
    simulation's schedule at its samples, moved by the shift), which the plots take as their x."""
    test = CreateKCTest("2.5")
    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py")) as rig:
        simulated = rig.run(test)
        made = measure(rig, test, simulated, seed=1)
    c = compare(read_measurement(write_spmm(made, tmp_path, "m_2.5")["csv"]).result, simulated, test)
    view = c.alignment.measured
    assert view.schedule is None
    schedule = simulated.schedule
    expected = np.interp(view.time - c.alignment.shift, schedule.times, schedule.real_values(["FL.hub_Fx"], [0.0])[:, 0])
    np.testing.assert_allclose(quantity(view, test, "FL hub Fx"), expected)
    assert np.ptp(expected) > 1000.0  # N: the sweep is in it
    assert quantity(view, test, "FL hub Fy") is None
    report = compared_test(c, test)
    assert report.plots and all(len(d.measured) == len(d.lines) > 0 for d in report.plots)


@pytest.mark.parametrize("no", ["1.1", "4.1"])
def test_a_per_loop_file_without_time_is_compared(runs, tmp_path, no):
    """A rig file of its loops alone, 1024 samples each, no time column: read with samples_per_loop and
    loop_time, it is aligned (its t = 0 is the sweep's start), both loops counted, nothing flagged."""
    test, simulated, made, path = runs[no]
    lines = path.read_text(encoding="utf-8").splitlines()
    start = made.raw.phases[test.phase][0] + (made.result.time[0] - made.raw.time[0])  # the sweep, in its clock
    first = int(np.searchsorted(made.result.time, start - 1e-9))
    rows = lines[:2] + lines[2 + first : 2 + first + 2 * 1024]
    per_loop = tmp_path / f"loops_{no}.csv"
    per_loop.write_text("\n".join(",".join(row.split(",")[1:]) for row in rows) + "\n", encoding="utf-8")
    measured = read_measurement(per_loop, samples_per_loop=1024, loop_time=test.cycle_time)
    assert measured.loops == 2 and measured.result.time[0] == 0.0
    c = compare(measured.result, simulated, test)
    step = test.cycle_time / 1024
    assert c.alignment.shift == pytest.approx(-simulated.phases[test.phase][0], abs=0.5 * step)
    assert c.alignment.cycles_measured == 2
    assert c.out_of_band == ()
    assert {m.metric for m in c.metrics if m.flag == "n/a" and math.isfinite(m.simulated)} <= NOT_MAPPED
