"""KCResult: channel access, DataFrame, CSV round trip."""

import math

import numpy as np
import pandas as pd
import pytest

from kcengine import CHANNELS, ChannelError, KCResult
from kcengine.results.formats.csv import read_csv, write_csv


@pytest.fixture
def result():
    t = np.linspace(0.0, 1.0, 11)
    return KCResult.from_channels(
        t,
        {
            "FL toe": 0.1 * t,
            10: 3000.0 + t,
            "FL wheel centre y": 0.5 * t,
            "FL.wc_y_setup": np.full(11, 740.0),
            "body z": -t,
        },
        phases={"bounce": (0.2, 1.0)},
        setup_offsets={"FL Fz": 3000.0, "FL wheel centre y": 740.0},
        vehicle_name="test car",
        metadata={"schedule": "bounce", "sample_rate": 10.0},
    )


def test_get_channel_by_number_name_rig_name_and_fmu_variable(result):
    toe = result.get_channel("FL toe")
    for query in (4, "FL toe", "FrontLHwheeltoeindeg", "FL.toe", "fl toe"):
        np.testing.assert_array_equal(result.get_channel(query), toe)
    np.testing.assert_allclose(toe, 0.1 * result.time)
    assert result.channel(10).name == "FL Fz"
    with pytest.raises(ValueError):
        toe[0] = 1.0  # read-only


def test_unknown_and_unrecorded_channels(result):
    with pytest.raises(ChannelError) as info:
        result.get_channel("FL too")
    assert any("FL toe" in m for m in info.value.close_matches)
    with pytest.raises(ChannelError) as info:
        result.get_channel("FR toe")  # in the table, not in this result
    assert "not recorded" in str(info.value)
    with pytest.raises(KeyError):
        result.get_channel(999)


def test_channels_sorted_by_number_and_table(result):
    assert [ch.number for ch in result.channels] == [2, 4, 10, 24, 121]
    frame = result.channel_table()
    assert frame.loc[10, "setup_offset"] == 3000.0 and math.isnan(frame.loc[4, "setup_offset"])
    assert result.setup_offset("FL Fz") == 3000.0 and result.setup_offset("FL toe") is None


def test_phase_mask(result):
    mask = result.phase_mask("bounce")
    assert mask.sum() == 9 and not mask[:2].any()
    with pytest.raises(KeyError):
        result.phase_mask("roll")


def test_to_dataframe(result):
    frame = result.to_dataframe()
    assert list(frame.columns) == [
        "FL wheel centre y [mm]",
        "FL toe [deg]",
        "FL Fz [N]",
        "FL wheel centre y setup [mm]",
        "body z [mm]",
    ]
    assert frame.index.name == "time [s]"
    assert frame["FL Fz [N]"].iloc[-1] == pytest.approx(3001.0)


def test_csv_round_trip(result, tmp_path):
    path = write_csv(result, tmp_path / "sub" / "r.csv")
    back = read_csv(path)
    np.testing.assert_allclose(back.time, result.time)
    assert [ch.number for ch in back.channels] == [ch.number for ch in result.channels]
    for ch in result.channels:
        np.testing.assert_allclose(back.get_channel(ch.number), result.get_channel(ch.number), rtol=1e-9)
    assert dict(back.setup_offsets) == dict(result.setup_offsets)
    assert back.phases == result.phases
    assert back.vehicle_name == "test car"
    assert back.metadata["schedule"] == "bounce" and back.metadata["sample_rate"] == 10.0


def test_csv_layout_readable_by_pandas(result, tmp_path):
    path = write_csv(result, tmp_path / "r.csv")
    lines = path.read_text().splitlines()
    names = next(i for i, line in enumerate(lines) if line.startswith("time,"))
    assert lines[names + 1] == "s,mm,deg,N,mm,mm"
    numbers = next(line for line in lines if line.startswith("#channel,")).split(",")
    offsets = next(line for line in lines if line.startswith("#setup_offset,")).split(",")
    assert numbers[1:] == ["2", "4", "10", "24", "121"]
    assert float(offsets[1]) == 740.0 and float(offsets[3]) == 3000.0  # aligned with their columns
    frame = pd.read_csv(path, comment="#", header=[0, 1])
    assert frame.shape == (11, 6)
    assert frame[("FL Fz", "N")].iloc[0] == pytest.approx(3000.0)


def test_shape_and_offsets_are_checked():
    with pytest.raises(ValueError):
        KCResult(np.zeros(3), np.zeros((2, 1)), [CHANNELS.lookup(4)])
    with pytest.raises(ChannelError, match="FL Fz"):
        KCResult.from_channels([0.0], {"FL toe": [0.0]}, setup_offsets={"FL Fz": 1.0})


def test_channel_tables_of_results_keep_their_own_descriptions():
    """Channels compare equal whatever their descriptions (documentation, not identity), so the cached
    lookup table must still give each result the descriptions its rig recorded."""
    import dataclasses

    base = [CHANNELS.lookup(n) for n in (1, 4)]
    other = [dataclasses.replace(ch, description=f"another build's {ch.name}") for ch in base]
    data = np.zeros((3, 2))
    first = KCResult(np.arange(3.0), data, base)
    second = KCResult(np.arange(3.0), data, other)
    assert list(second.channel_table()["description"]) == [ch.description for ch in other]
    assert list(first.channel_table()["description"]) == [ch.description for ch in base]
