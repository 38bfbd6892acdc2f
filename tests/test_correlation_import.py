"""Measurements made by the rig itself (the real FMU), written as a physical rig would write them and
read back into kcrig channels.

Each file is made from a run through the inverse of a channel map, with some units changed (m, rad,
kN, kN.m), a sign flipped and offsets added, resampled onto another rate with a shifted start and a
clock of its own, and noise added. The test computes what must come back (the run interpolated at the
file's times, plus the noise it added, converted with constants written out here) and checks the
read against it to rounding, and against the run within the noise and interpolation error added.
"""

from __future__ import annotations

import csv
import hashlib
import math
import pickle
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from kcengine import CHANNELS, KCResult
from kcengine.correlation import (
    ChannelMap,
    read_channel_map_csv,
    read_measurement,
    spmm_channel_map,
    spmm_map_path,
)
from kcengine.plan.standard import roll_schedule

# kcrig channel -> (measured unit, measured value per kcrig unit, sign, offset in the measured unit)
CHANGED = {
    "FL wheel centre x": ("m", 1e-3, 1.0, 0.0),
    "FL toe": ("rad", math.pi / 180.0, 1.0, 0.0),
    "FL camber": ("deg", 1.0, -1.0, 0.0),
    "FL Fz": ("kN", 1e-3, 1.0, 0.0),
    "RL toe": ("deg", 1.0, 1.0, 0.25),
    "FR Mz": ("kN.m", 1e-3, -1.0, 0.01),
    "table roll": ("rad", math.pi / 180.0, 1.0, 0.0),
    "RR wheel centre z": ("mm", 1.0, 1.0, -3.5),
}
NOISE = {"mm": 0.02, "m": 2e-5, "deg": 0.002, "rad": 3.5e-5, "N": 2.0, "kN": 2e-3, "N.m": 0.5, "kN.m": 5e-4}
FROM_FILE = "body roll"  # its map row leaves the unit blank: the file's units row says it
LEFT_OUT = "RR spin"  # the map names it, the file lacks it
RATE = 64.0  # Hz, the file's (the run's is 100)
CLOCK = 7.3  # s, the file's time at the run's t = -LEAD
LEAD = 0.5  # s the file starts before the run (the rig sat at set-up)


@pytest.fixture(scope="module")
def run(rig) -> KCResult:
    return rig.run(roll_schedule(period_s=4.0, sample_rate=100.0))


def _write_map(path: Path, rows: list[tuple[str, str, str, float, float]]) -> ChannelMap:
    with path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(["measured_name", "measured_unit", "kcrig_channel", "sign", "offset", "note"])
        for name, unit, target, sign, offset in rows:
            writer.writerow([name, unit, target, repr(sign), repr(offset), ""])
    return read_channel_map_csv(path)


class Synthetic:
    """A measurement written from a run: the file's columns and what reading them must give."""

    def __init__(self, run: KCResult, seed: int = 11) -> None:
        rng = np.random.default_rng(seed)
        n = int(math.floor((run.time[-1] + LEAD) * RATE)) + 1
        self.s = -LEAD + np.arange(n) / RATE  # the run's time at each file sample
        self.time = CLOCK + np.arange(n) / RATE  # the file's clock
        self.columns: list[tuple[str, str, np.ndarray]] = [("Time", "s", self.time)]
        self.map_rows: list[tuple[str, str, str, float, float]] = [("Time", "s", "time", 1.0, 0.0)]
        self.expected: dict[str, np.ndarray] = {}  # kcrig channel -> what must be read
        self.truth: dict[str, np.ndarray] = {}  # kcrig channel -> the run at the file's times
        self.noise: dict[str, float] = {}  # kcrig channel -> largest noise added, kcrig unit
        for entry in spmm_channel_map():
            ch = entry.channel
            if ch is None:
                continue
            unit, factor, sign, offset = CHANGED.get(ch.name, (entry.measured_unit, 1.0, 1.0, 0.0))
            assert ch.name in CHANGED or unit == ch.unit  # the shipped map is in kcrig's units
            truth = np.interp(self.s, run.time, run.get_channel(ch))
            noise = rng.normal(0.0, NOISE[unit], n)
            measured = sign * truth * factor + offset + noise  # the inverse of the map's row
            self.map_rows.append((entry.measured_name, "" if ch.name == FROM_FILE else unit, ch.name, sign, offset))
            if ch.name == LEFT_OUT:
                continue
            file_unit = "Degs" if ch.name == FROM_FILE else unit
            self.columns.append((entry.measured_name, file_unit, measured))
            self.truth[ch.name] = truth
            self.expected[ch.name] = truth + sign * noise / factor
            self.noise[ch.name] = float(np.max(np.abs(noise))) / factor
        self.columns.append(("Thermocouple1", "degC", 20.0 + rng.normal(0, 0.1, n)))
        self.columns.append(("FLHForceRollCentreHeightmm", "mm", rng.normal(0, 1.0, n)))
        self.map_rows.append(("FLHForceRollCentreHeightmm", "mm", "ignore", 1.0, 0.0))

    def map_for(self, fmt: str) -> list[tuple[str, str, str, float, float]]:
        """The map's rows; a MATLAB file carries no units, so there the map gives every one."""
        if fmt != "mat":
            return self.map_rows
        units = {name: unit for name, unit, _ in self.columns}
        return [(n, u or units.get(n, u), t, s, o) for n, u, t, s, o in self.map_rows]

    def write(self, path: Path) -> Path:
        """The file in the format its suffix names: CSV (names and units rows), MATLAB, MDF4."""
        if path.suffix == ".mat":
            scipy.io.savemat(path, {name: values[:, None] for name, _, values in self.columns})
        elif path.suffix == ".mf4":
            from asammdf import MDF, Signal

            mdf = MDF(version="4.10")
            mdf.append([Signal(values, self.time, name=name, unit=unit) for name, unit, values in self.columns[1:]],
                       acq_name="SPMM", common_timebase=True)
            mdf.save(path, overwrite=True)
            mdf.close()
        else:
            with path.open("w", newline="", encoding="utf-8") as f:
                f.write("# SPMM export\n# test: roll\n")
                writer = csv.writer(f)
                writer.writerow([name for name, _, _ in self.columns])
                writer.writerow([unit for _, unit, _ in self.columns])
                writer.writerows(np.column_stack([v for _, _, v in self.columns]).tolist())
        return path


def _check_against_the_run(m, syn: Synthetic, run: KCResult) -> None:
    """What was read is what was written (to rounding), and the run within the noise added."""
    got = {ch.name for ch in m.result.channels}
    assert got == set(syn.expected)
    for name, expected in syn.expected.items():
        read = m.result.get_channel(name)
        scale = max(1.0, float(np.max(np.abs(expected))))
        np.testing.assert_allclose(read, expected, rtol=0, atol=1e-9 * scale, err_msg=name)
        assert np.max(np.abs(read - syn.truth[name])) <= syn.noise[name] + 1e-9 * scale, name
        # On the run's own grid: interpolating the file back adds the interpolation error of the
        # file's grid, computed here from the run itself, to the noise.
        inside = (run.time >= syn.s[0]) & (run.time <= syn.s[-1])
        back = np.interp(run.time[inside], syn.s, read)
        chord = np.interp(run.time[inside], syn.s, syn.truth[name])
        bound = np.abs(chord - run.get_channel(name)[inside]) + syn.noise[name] + 1e-9 * scale
        assert np.all(np.abs(back - run.get_channel(name)[inside]) <= bound), name


# ---------------------------------------------------------------------------------------------- the formats
@pytest.mark.parametrize("fmt", ["csv", "mat", "mf4"])
def test_a_measurement_with_spmm_names_reads_back_as_the_run(run, tmp_path, fmt):
    syn = Synthetic(run)
    cmap = _write_map(tmp_path / "map.csv", syn.map_for(fmt))
    path = syn.write(tmp_path / f"roll.{fmt}")
    m = read_measurement(path, cmap)
    _check_against_the_run(m, syn, run)
    assert m.format == {"csv": "csv", "mat": "mat", "mf4": "mdf4"}[fmt]
    assert m.channel_map is cmap and not m.kcrig_file
    assert m.sha256 == hashlib.sha256(path.read_bytes()).hexdigest()
    assert m.result.metadata["measurement_sha256"] == m.sha256
    assert m.sample_rate == pytest.approx(RATE, rel=1e-12)
    assert m.result.time[0] == pytest.approx(CLOCK) and m.result.metadata["sample_rate"] == m.sample_rate
    assert m.missing == (CHANNELS.lookup(LEFT_OUT),)
    assert m.unmapped == ("Thermocouple1",)
    assert m.ignored == ("FLHForceRollCentreHeightmm",)
    assert m.result.setup_offsets == {} and m.resampled == ()  # no set-up values given, one rate
    summary = m.summary()
    assert "Thermocouple1" in summary and LEFT_OUT in summary and "64 Hz" in summary
    back = pickle.loads(pickle.dumps(m))  # to a worker process and back
    assert back.sha256 == m.sha256 and back.missing == m.missing and back.channel_map[1] == m.channel_map[1]
    np.testing.assert_array_equal(back.result.data, m.result.data)


def test_a_semicolon_csv_in_units_of_its_own_with_blank_cells(tmp_path):
    """The shipped map says deg and N; the file's units row says rad and kN, and is taken at its word."""
    path = tmp_path / "m.csv"
    path.write_text(
        "Time;FrontLHwheeltoeindeg;FrontLHwheelForceZN\n[s];[rad];[kN]\n0;0.1;3.5\n0.5;;3.6\n1.0;0.3;nan\n",
        encoding="utf-8",
    )
    m = read_measurement(path)
    np.testing.assert_array_equal(m.result.time, [0.0, 0.5, 1.0])
    np.testing.assert_allclose(m.result.get_channel("FL toe"), np.array([0.1, np.nan, 0.3]) * 180.0 / math.pi)
    np.testing.assert_allclose(m.result.get_channel("FL Fz"), [3500.0, 3600.0, np.nan])
    assert m.sample_rate == pytest.approx(2.0)


def test_a_semicolon_csv_with_decimal_commas(tmp_path):
    path = tmp_path / "m.csv"
    path.write_text("Time;FrontLHwheeltoeindeg\ns;deg\n0;0,125\n0,5;-1,5e-1\n", encoding="utf-8")
    m = read_measurement(path)
    np.testing.assert_array_equal(m.result.time, [0.0, 0.5])
    np.testing.assert_array_equal(m.result.get_channel("FL toe"), [0.125, -0.15])


def test_decimal_commas_found_beyond_a_first_row_of_whole_numbers(tmp_path):
    """``0;0;0`` at t = 0 has no comma: a later row's cells say that the comma is the decimal mark."""
    path = tmp_path / "m.csv"
    path.write_text("# rig 3, 1,5 bar\nTime;FrontLHwheeltoeindeg;FrontLHwheelForceZN\ns;deg;N\n0;0;3500\n"
                    "0,5;1,25;3500,5\n1;-0,5;3501\n", encoding="utf-8")
    m = read_measurement(path)
    np.testing.assert_array_equal(m.result.time, [0.0, 0.5, 1.0])
    np.testing.assert_array_equal(m.result.get_channel("FL toe"), [0.0, 1.25, -0.5])
    np.testing.assert_array_equal(m.result.get_channel("FL Fz"), [3500.0, 3500.5, 3501.0])
    path.write_text("# 1,5 bar\nTime;FrontLHwheeltoeindeg\ns;deg\n0;0\n0.5;1.25\n", encoding="utf-8")
    np.testing.assert_array_equal(read_measurement(path).result.get_channel("FL toe"), [0.0, 1.25])  # a comment's comma


def test_an_offset_is_in_the_maps_unit_when_the_file_has_another(tmp_path):
    cmap = _write_map(tmp_path / "map.csv", [("t", "s", "time", 1.0, 0.0), ("Z", "mm", "FL wheel centre z", -1.0, 5.0)])
    path = tmp_path / "m.csv"
    path.write_text("t,Z\ns,m\n0,0.005\n1,0.015\n", encoding="utf-8")
    m = read_measurement(path, cmap)
    np.testing.assert_allclose(m.result.get_channel("FL wheel centre z"), [0.0, -10.0], atol=1e-12)


# ---------------------------------------------------------------------------------------------- MATLAB
def test_an_spmm_mat_with_set_up_values_gives_the_runs_channels_and_offsets(run, tmp_path):
    """SPMM .mat: one struct per channel (samples as measured, the set-up value beside them): a
    channel that reads 0 at set-up in kcrig has its set-up value taken off, and the set-up offsets
    of the wheel centres and pad loads come back as the run's."""
    variables: dict[str, object] = {"Time": run.time[:, None], "TestName": "roll"}
    expected: dict[str, np.ndarray] = {}
    set_up: dict[str, float] = {}
    for entry in spmm_channel_map():
        ch = entry.channel
        if ch is None:
            continue
        k = np.array(run.get_channel(ch))
        offset = run.setup_offset(ch)
        if offset is None:  # a sensor's own zero, for channels kcrig keeps no offset of
            offset = 10.0 + ch.number / 7.0
        raw = k + offset if ch.relative_to_setup else k
        variables[entry.measured_name] = {"data": raw[:, None], "setupoffset": offset}
        expected[ch.name] = k
        set_up[ch.name] = offset
    path = tmp_path / "roll.mat"
    scipy.io.savemat(path, variables)
    m = read_measurement(path)
    assert m.format == "mat" and m.unmapped == () and m.missing == ()
    for name, k in expected.items():
        np.testing.assert_allclose(m.result.get_channel(name), k, rtol=0, atol=1e-9 * max(1.0, abs(set_up[name])))
    assert set(m.result.setup_offsets) == set(run.setup_offsets)
    for name, offset in run.setup_offsets.items():
        assert m.result.setup_offset(name) == pytest.approx(offset, rel=1e-15), name
    assert dict(m.setup_values) == pytest.approx(set_up)
    np.testing.assert_array_equal(m.result.time, run.time)


def test_another_loop_count_without_a_time_channel(rig, tmp_path):
    """Two loops of 256 samples (a rig sampling per loop), no time variable: the sampling given
    makes the time base, and the loop count is reported."""
    run = rig.run(roll_schedule(period_s=4.0, cycles=2, sample_rate=RATE))
    start = int(np.searchsorted(run.time, run.phases["roll"][0] - 1e-9))
    rows = slice(start, start + 512)
    names = {"FrontLHwheeltoeindeg": "FL toe", "CentreTableRollAngledeg": "table roll", "RearRHwheelForceYN": "RR Fy"}
    path = tmp_path / "loops.mat"
    scipy.io.savemat(path, {measured: np.array(run.get_channel(kc))[rows] for measured, kc in names.items()})
    m = read_measurement(path, samples_per_loop=np.int64(256), loop_time=4.0)
    assert (m.samples_per_loop, m.loops, m.sample_rate) == (256, 2.0, pytest.approx(RATE))
    assert m.result.metadata["sampling"] == "per loop" and m.result.metadata["loop_time"] == pytest.approx(4.0)
    np.testing.assert_allclose(m.result.time, np.arange(512) / RATE, rtol=0, atol=1e-12)
    for kc in names.values():
        np.testing.assert_array_equal(m.result.get_channel(kc), run.get_channel(kc)[rows])
    assert len(m.missing) == len(spmm_channel_map().channels) - 3
    same = read_measurement(path, sample_rate=RATE)
    np.testing.assert_array_equal(same.result.time, m.result.time)
    assert same.loops is None


# ---------------------------------------------------------------------------------------------- MDF4
def test_an_mdf4_with_units_of_its_own_and_two_rates(run, tmp_path):
    """Units from the file (the map leaves them blank), one channel group at the run's rate and one
    at half of it: the slow group is put onto the fast one's time base and said so."""
    from asammdf import MDF, Signal

    cmap = _write_map(
        tmp_path / "map.csv",
        [("time", "", "time", 1.0, 0.0)]
        + [(e.measured_name, "", e.channel.name, 1.0, 0.0) for e in spmm_channel_map() if e.channel is not None],
    )
    units = {"FL toe": ("Deg", 1.0), "FL wheel centre y": ("m", 1e-3), "FR Mx": ("N.m", 1.0),
             "FL Fz": ("kN", 1e-3), "RL Fz": ("N", 1.0), "table z": ("[mm]", 1.0)}
    slow = {"FL Fz", "RL Fz"}
    fast_time = 2.0 + run.time
    slow_time = fast_time[1::2]  # starts after and ends before the fast group
    names = {e.channel.name: e.measured_name for e in spmm_channel_map() if e.channel is not None}
    fast = [Signal(np.array(run.get_channel(kc)) * f, fast_time, name=names[kc], unit=u)
            for kc, (u, f) in units.items() if kc not in slow]
    slower = [Signal(np.array(run.get_channel(kc))[1::2] * f, slow_time, name=names[kc], unit=u)
              for kc, (u, f) in units.items() if kc in slow]
    slower.append(Signal(np.zeros(slow_time.size), slow_time, name="Strain1", unit="-"))
    mdf = MDF(version="4.10")
    mdf.append(fast, acq_name="fast", common_timebase=True)
    mdf.append(slower, acq_name="slow", common_timebase=True)
    path = tmp_path / "roll.mf4"
    mdf.save(path, overwrite=True)
    mdf.close()

    m = read_measurement(path, cmap)
    assert m.format == "mdf4" and m.unmapped == ("Strain1",)
    assert set(m.resampled) == {names[kc] for kc in slow}
    np.testing.assert_array_equal(m.result.time, fast_time)
    for kc in units:
        read = m.result.get_channel(kc)
        if kc in slow:
            expected = np.interp(fast_time, slow_time, np.array(run.get_channel(kc))[1::2])
            expected[(fast_time < slow_time[0]) | (fast_time > slow_time[-1])] = np.nan  # never extrapolated
        else:
            expected = run.get_channel(kc)
        np.testing.assert_allclose(read, expected, rtol=1e-12, atol=1e-12, err_msg=kc)


# ---------------------------------------------------------------------------------------------- kcrig's own
@pytest.mark.parametrize("suffix", [".xml", ".csv", ".mat", ".mf4"])
def test_kcrig_result_files_are_read_as_they_are(run, tmp_path, suffix):
    path = run.save(tmp_path / f"run{suffix}")
    m = read_measurement(path, spmm_map_path())  # a map given is not used: the channels are kcrig's
    assert m.format == "kcrig " + {".xml": "xml", ".csv": "csv", ".mat": "mat", ".mf4": "mdf4"}[suffix]
    assert m.kcrig_file and m.channel_map is None and m.unmapped == () and m.missing == ()
    assert m.result.channels == run.channels
    np.testing.assert_array_equal(m.result.data, run.data)
    np.testing.assert_array_equal(m.result.time, run.time)
    assert dict(m.result.setup_offsets) == dict(run.setup_offsets)
    assert m.sample_rate == pytest.approx(100.0, rel=1e-12)
    assert m.result.metadata["measurement_sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
