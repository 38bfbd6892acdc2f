"""kcrig's own MDF 4.10 writer (kcengine/results/formats/mdf_blocks.py) read back by asammdf, an
independent reader: every channel's name, unit and samples (bit for bit, NaN, -0, infinities,
subnormals included), the master, the record layout, the inputs group, the header's time, the
file history; a result of every channel of the channel table on the real FMU; no samples."""

from __future__ import annotations

import datetime as dt
import struct
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from kcengine import KCResult, VirtualKCTestRig
from kcengine.channels import CHANNELS
from kcengine.plan.standard import bounce_schedule
from kcengine.results.formats.mdf import CHANNEL_GROUP, INPUT_GROUP, write_mdf
from kcengine.results.formats.mdf_blocks import MDF_VERSION

asammdf = pytest.importorskip("asammdf")


def _bits(values) -> np.ndarray:
    return np.ascontiguousarray(values, dtype=np.float64).view(np.uint64)


def _group(mdf, name: str) -> int:
    return [g.channel_group.acq_name for g in mdf.groups].index(name)


def _check_group(mdf, index: int, time: np.ndarray, named: dict[str, tuple[str, np.ndarray]]) -> None:
    """Group ``index`` holds exactly ``named`` (name -> (unit, samples)) after its master, in order."""
    group = mdf.groups[index]
    master = mdf.masters_db[index]
    assert (group.channels[master].name, group.channels[master].unit) == ("time", "s")
    assert group.channel_group.cycles_nr == time.size
    assert group.channel_group.samples_byte_nr == 8 * (len(named) + 1)
    others = [(i, c) for i, c in enumerate(group.channels) if i != master]
    assert [(c.name, c.unit) for _, c in others] == [(name, unit) for name, (unit, _) in named.items()]
    for (position, channel), (_, samples) in zip(others, named.values(), strict=True):
        signal = mdf.get(group=index, index=position, raw=True)
        assert signal.samples.dtype == np.float64 and channel.bit_count == 64
        np.testing.assert_array_equal(_bits(signal.samples), _bits(samples), err_msg=channel.name)
        np.testing.assert_array_equal(_bits(signal.timestamps), _bits(time))


def test_every_channel_reads_back_through_asammdf(tmp_path):
    """A result with every channel of the channel table, each a different kind of samples, and two
    recorded inputs: asammdf reads every name, unit and sample bit for bit."""
    rng = np.random.default_rng(12)
    n = 1537  # not a multiple of the writer's chunk of records
    time = np.arange(n) / 1000.0
    special = np.array([-0.0, np.nan, np.inf, -np.inf, 5e-324, 1.7976931348623157e308, -2.2250738585072014e-308])
    columns = {}
    for k, ch in enumerate(CHANNELS):
        kind = k % 4
        values = (rng.standard_normal(n) * 10.0 ** rng.integers(-8, 8) if kind == 0 else
                  np.full(n, float(k)) if kind == 1 else
                  rng.integers(0, 2**64, n, dtype=np.uint64).view(np.float64) if kind == 2 else
                  np.repeat(rng.standard_normal(n // 100 + 1), 100)[:n])
        values[: special.size] = np.roll(special, k)
        columns[ch.number] = values
    base = KCResult.from_channels(time, columns, metadata={"date": "2026-03-04T05:06:07+02:00"})
    result = KCResult(base.time, base.data, base.channels, metadata=base.metadata,
                      inputs={"table_z": np.sin(time), "steer": np.cos(time)})
    path = write_mdf(result, tmp_path / "all.mf4")
    raw = path.read_bytes()
    assert raw[:8] == b"MDF     " and raw[8:16] == f"{MDF_VERSION:<8}".encode()
    assert struct.unpack_from("<H", raw, 28)[0] == 410
    with asammdf.MDF(path) as mdf:
        assert mdf.version == "4.10"
        assert [g.channel_group.acq_name for g in mdf.groups] == [CHANNEL_GROUP, INPUT_GROUP]
        _check_group(mdf, 0, time, {ch.name: (ch.unit, result.get_channel(ch.number)) for ch in result.channels})
        _check_group(mdf, 1, time, {name: ("", values) for name, values in result.inputs.items()})
        assert mdf.header.start_time == dt.datetime(2026, 3, 4, 5, 6, 7, tzinfo=dt.timezone(dt.timedelta(hours=2)))
        history = ET.fromstring(mdf.file_history[0].comment)
        assert history.findtext("tool_id") == "kcrig"


def test_a_real_result_and_an_empty_one(tmp_path):
    """A bounce test on the real FMU, and a result without samples: asammdf reads what was written."""
    with VirtualKCTestRig() as rig:
        real = rig.run(bounce_schedule(period_s=1.0), record_inputs=True)
    for name, result in (("real", real), ("empty", KCResult.from_channels([], {"FL toe": [], "FL Fz": []}))):
        path = write_mdf(result, tmp_path / f"{name}.mf4")
        with asammdf.MDF(path) as mdf:
            _check_group(mdf, _group(mdf, CHANNEL_GROUP), np.asarray(result.time),
                         {ch.name: (ch.unit, result.get_channel(ch.number)) for ch in result.channels})
            if result.inputs:
                _check_group(mdf, _group(mdf, INPUT_GROUP), np.asarray(result.time),
                             {k: ("", v) for k, v in result.inputs.items()})
