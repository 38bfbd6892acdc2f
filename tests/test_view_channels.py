"""The geometry channels are recorded on request only: the default channel list, the default result and
its file are those of before the geometry group; asking for geometry adds the group and changes
nothing else."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from kcengine import CHANNELS, ScheduleError, VirtualKCTestRig
from kcengine.plan.standard import bounce_schedule
from kcengine.variables import catalog_from_csv
from tests.conftest import FMU_PATH, require_built
from tests.test_engine_channels import VARIABLES_CSV

BEFORE = 175
"""Channels every result had before the geometry group (numbers 1-200)."""


@pytest.fixture(scope="module")
def runs():
    schedule = bounce_schedule(period_s=2.0, sample_rate=25.0)
    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py")) as rig:
        plain = rig.run(schedule)
        geometry = rig.run(schedule, geometry=True)
        again = rig.run(schedule)  # after a geometry run: the default again
        channels = rig.channels
    return plain, geometry, again, channels


def test_the_geometry_group_is_on_request_and_the_rest_is_as_before():
    on_request = [ch for ch in CHANNELS if ch.on_request]
    assert {ch.number for ch in on_request} == {first + k for first in range(201, 302, 10) for k in range(6)}
    assert all(ch.fmu_variable.startswith("pose.") for ch in on_request)
    default = CHANNELS.recorded()
    assert len(default) == BEFORE and max(ch.number for ch in default) == 200
    assert CHANNELS.recorded(geometry=True) == tuple(CHANNELS)
    variables = catalog_from_csv(VARIABLES_CSV)
    pose_outputs = {v.name for v in variables.values() if v.name.startswith("pose.")}
    assert pose_outputs == {ch.fmu_variable for ch in on_request}  # every pose output has its channel
    geo = variables["geometry_outputs"]
    assert (geo.type, geo.causality, geo.variability, geo.start) == ("Boolean", "parameter", "fixed", False)


def test_a_default_run_records_the_default_channels_and_geometry_adds_only_its_group(runs):
    plain, geometry, again, channels = runs
    assert channels == CHANNELS.recorded() and plain.channels == CHANNELS.recorded()
    assert again.channels == plain.channels
    assert geometry.channels == tuple(CHANNELS)
    assert plain.metadata["geometry"] is False and geometry.metadata["geometry"] is True
    n = len(plain.channels)
    assert [ch.number for ch in geometry.channels[:n]] == [ch.number for ch in plain.channels]
    # the geometry outputs change nothing else, to the bit; a default run after one is the same again
    np.testing.assert_array_equal(geometry.data[:, :n], plain.data)
    np.testing.assert_array_equal(again.data, plain.data)
    # the poses were computed at every sample: the design frame's origin (the front axle) is ~1275 mm
    # ahead of the vehicle axes' origin between the wheels
    assert np.all(np.abs(geometry.get_channel("FL upright pose x") - 1275.0) < 20.0)
    assert dict(geometry.setup_offsets) == dict(plain.setup_offsets)


def test_a_default_result_file_has_the_default_columns(runs, tmp_path):
    plain, geometry, _, _ = runs
    path = plain.save(tmp_path / "plain.csv")
    with path.open(newline="", encoding="utf-8") as f:
        rows = {row[0]: row[1:] for row in csv.reader(f) if row and row[0] in ("#channel", "time")}
    assert [int(n) for n in rows["#channel"]] == [ch.number for ch in CHANNELS.recorded()]
    assert rows["time"] == [ch.name for ch in CHANNELS.recorded()]
    wide = geometry.save(tmp_path / "geometry.mf4")
    from asammdf import MDF

    with MDF(wide) as mdf:
        names = {ch.name for group in mdf.groups for ch in group.channels}
    assert {ch.name for ch in CHANNELS} <= names  # the on-request channels go into files like any other
    back = type(geometry).load(wide)
    np.testing.assert_array_equal(back.get_channel("FL upright pose rotation x"),
                                  geometry.get_channel("FL upright pose rotation x"))


def test_geometry_is_asked_for_by_the_rig_option_not_the_parameter():
    with pytest.raises(ScheduleError, match="geometry=True"):
        VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py"),
                         parameters={"geometry_outputs": True})
    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py"), geometry=True) as rig:
        assert rig.channels == tuple(CHANNELS)
        result = rig.run(bounce_schedule(period_s=1.0, sample_rate=10.0))
        assert result.channels == tuple(CHANNELS)
        assert rig.run(bounce_schedule(period_s=1.0, sample_rate=10.0), geometry=False).channels == CHANNELS.recorded()
