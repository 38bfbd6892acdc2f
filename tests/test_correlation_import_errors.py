"""Measurement files that cannot be read as asked: each error names the file and the row, column,
variable or channel at fault, and what was expected."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from kcengine.correlation import ChannelMapError, MeasurementFileError, UnitError, read_measurement
from kcengine.errors import KcrigError


def _csv(tmp_path: Path, text: str, name: str = "m.csv") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _map(tmp_path: Path, rows: str) -> Path:
    return _csv(tmp_path, "measured_name,measured_unit,kcrig_channel,sign,offset,note\n" + rows, "map.csv")


def test_a_missing_units_row_is_named(tmp_path):
    path = _csv(tmp_path, "# exported\nTime,FrontLHwheeltoeindeg\n0,0.1\n1,0.2\n")
    with pytest.raises(MeasurementFileError) as info:
        read_measurement(path)
    err = info.value
    assert err.path == str(path) and err.where == "row 3"
    assert "units row" in err.expected and "units row is missing" in err.got
    assert isinstance(err, KcrigError) and isinstance(err, ValueError)


def test_a_file_with_only_a_names_row(tmp_path):
    with pytest.raises(MeasurementFileError, match="row 2: expected a units row"):
        read_measurement(_csv(tmp_path, "Time,FrontLHwheeltoeindeg\n"))


def test_an_unknown_unit_in_the_file_names_channel_and_file(tmp_path):
    path = _csv(tmp_path, "Time,ToeL\ns,furlong\n0,1\n1,2\n")
    with pytest.raises(UnitError) as info:
        read_measurement(path, _map(tmp_path, "ToeL,,FL toe,,,\n"))
    err = info.value
    assert (err.channel, err.unit, err.source) == ("ToeL", "furlong", str(path))


def test_a_file_unit_of_another_kind_than_the_maps(tmp_path):
    path = _csv(tmp_path, "Time,ToeL\ns,mm\n0,1\n1,2\n")
    with pytest.raises(UnitError) as info:
        read_measurement(path, _map(tmp_path, "ToeL,deg,FL toe,,,\n"))
    text = str(info.value)
    assert "channel 'ToeL'" in text and "row 2" in text and "angle" in text and "length" in text


def test_a_mat_channel_needs_a_unit_in_the_map(tmp_path):
    path = tmp_path / "m.mat"
    scipy.io.savemat(path, {"ToeL": np.arange(4.0), "Time": np.arange(4.0)})
    with pytest.raises(UnitError) as info:
        read_measurement(path, _map(tmp_path, "Time,s,time,,,\nToeL,,FL toe,,,\n"))
    assert info.value.channel == "ToeL" and "the file gives none" in str(info.value)


def test_a_bad_number_names_row_and_column(tmp_path):
    path = _csv(tmp_path, "Time,FrontLHwheeltoeindeg,Other\ns,deg,-\n0,0.1,x\n# pause\n1,0..2,y\n")
    with pytest.raises(MeasurementFileError) as info:
        read_measurement(path)
    assert info.value.where == "row 5, column 2 ('FrontLHwheeltoeindeg')"
    assert info.value.got == "'0..2'"


def test_trailing_delimiters_are_not_channels(tmp_path):
    for text in ("Time,FrontLHwheeltoeindeg,\ns,deg,\n0,0.1,\n1,0.2,\n", "Time,FrontLHwheeltoeindeg\ns,deg\n0,0.1,\n1,0.2,,\n"):
        m = read_measurement(_csv(tmp_path, text))  # empty cells beyond the last name belong to no channel
        np.testing.assert_array_equal(m.result.get_channel("FL toe"), [0.1, 0.2])
        assert m.unmapped == ()
    path = _csv(tmp_path, "Time,,FrontLHwheeltoeindeg\ns,,deg\n0,1,0.1\n1,2,0.2\n")
    with pytest.raises(MeasurementFileError, match="row 1, column 2: expected a channel name"):
        read_measurement(path)


@pytest.mark.parametrize(("rows", "line", "got"), [
    ("0,0.1,2\n# a pause\n\n1,0.2\n2,0.3,4\n", 6, "2"),                      # a truncated row: not NaN
    ("0,0.1,2\n1,0.2,3,9\n2,0.3,4\n", 4, "4 with a value beyond the last name"),  # not dropped
    ("0,0.1,2\n1,0.2,3, 9 ,\n", 4, "5 with a value beyond the last name"),
])
def test_a_row_of_another_width_is_named(tmp_path, rows, line, got):
    path = _csv(tmp_path, "Time,FrontLHwheeltoeindeg,FrontLHwheelForceZN\ns,deg,N\n" + rows)
    with pytest.raises(MeasurementFileError) as info:
        read_measurement(path)
    assert (info.value.where, info.value.expected, info.value.got) == (f"row {line}", "3 cells (one per name)", got)


def test_two_file_channels_for_one_kcrig_channel(tmp_path):
    path = _csv(tmp_path, "Time,CamberA,CamberB\ns,deg,deg\n0,1,1\n1,2,2\n")
    cmap = _map(tmp_path, "Time,s,time,,,\nCamberA,deg,FL camber,,,\nCamberB,deg,5,,,\n")
    with pytest.raises(MeasurementFileError) as info:
        read_measurement(path, cmap)
    text = str(info.value)
    assert "'CamberA'" in text and "'CamberB'" in text and "map row 3" in text and "5 (FL camber)" in text


def test_a_time_that_does_not_rise(tmp_path):
    path = _csv(tmp_path, "Time,FrontLHwheeltoeindeg\ns,deg\n0,0.1\n1,0.2\n1,0.3\n")
    with pytest.raises(MeasurementFileError, match="samples 2 and 3"):
        read_measurement(path)


def test_no_time_and_no_sampling(tmp_path):
    path = tmp_path / "m.mat"
    scipy.io.savemat(path, {"FrontLHwheeltoeindeg": np.arange(4.0)})
    with pytest.raises(MeasurementFileError, match="a time channel \\(Time\\) or the sampling"):
        read_measurement(path)


def test_a_sample_rate_for_a_file_with_its_time(tmp_path):
    path = _csv(tmp_path, "Time,FrontLHwheeltoeindeg\ns,deg\n0,0.1\n1,0.2\n")
    with pytest.raises(MeasurementFileError, match="the file has its time base"):
        read_measurement(path, sample_rate=100.0)


@pytest.mark.parametrize(
    ("options", "says"),
    [
        ({"sample_rate": -1.0}, "sample_rate: expected a finite number > 0"),
        ({"samples_per_loop": 0}, "samples_per_loop: expected a whole number >= 1"),
        ({"loop_time": 45.0}, "loop_time: expected samples_per_loop given with it"),
        ({"sample_rate": 10.0, "samples_per_loop": 1024, "loop_time": 45.0}, "samples_per_loop / loop_time"),
    ],
)
def test_bad_sampling_options(tmp_path, options, says):
    path = _csv(tmp_path, "Time,FrontLHwheeltoeindeg\ns,deg\n0,0.1\n1,0.2\n")
    with pytest.raises(MeasurementFileError, match=says.replace("(", "\\(").replace(")", "\\)")):
        read_measurement(path, **options)


def test_a_matlab_v73_file_says_how_to_read_it(tmp_path):
    header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, HDF5 schema 1.00 .".ljust(116, b" ")
    path = tmp_path / "m.mat"
    path.write_bytes(header + b"\x00" * 8 + b"\x00\x02IM" + b"\x89HDF\r\n\x1a\n" + b"\x00" * 512)
    with pytest.raises(MeasurementFileError) as info:
        read_measurement(path)
    assert "v7.3" in info.value.got and "'-v7'" in info.value.got and "h5py" in info.value.expected


def test_foreign_bytes_and_unknown_suffixes(tmp_path):
    (tmp_path / "m.mat").write_bytes(b"not a mat file at all" * 10)
    with pytest.raises(MeasurementFileError, match="a MATLAB .mat file"):
        read_measurement(tmp_path / "m.mat")
    (tmp_path / "m.mf4").write_bytes(b"not an mdf file" * 10)
    with pytest.raises(MeasurementFileError, match="an ASAM MDF4 file"):
        read_measurement(tmp_path / "m.mf4")
    (tmp_path / "m.rpc").write_bytes(b"x")
    with pytest.raises(MeasurementFileError, match=r"\.csv, \.txt, \.mat, \.mf4, \.mdf, \.xml"):
        read_measurement(tmp_path / "m.rpc")
    with pytest.raises(MeasurementFileError, match="format: expected one of"):
        read_measurement(tmp_path / "m.rpc", format="rpc3")
    with pytest.raises(MeasurementFileError, match="no such file"):
        read_measurement(tmp_path / "absent.csv")


def test_a_broken_map_is_named_when_reading(tmp_path):
    path = _csv(tmp_path, "Time,ToeL\ns,deg\n0,1\n1,2\n")
    with pytest.raises(ChannelMapError, match="row 2, column 'kcrig_channel'"):
        read_measurement(path, _map(tmp_path, "ToeL,deg,FL tow,,,\n"))


def test_the_error_pickles_with_its_fields():
    err = MeasurementFileError("m.csv", "row 3", "a units row", "numbers")
    back = pickle.loads(pickle.dumps(err))
    assert (back.path, back.where, back.expected, back.got) == ("m.csv", "row 3", "a units row", "numbers")
    assert str(back) == str(err) == "measurement file 'm.csv' row 3: expected a units row, got numbers"


def test_a_file_the_map_knows_nothing_of(tmp_path):
    path = _csv(tmp_path, "Zeit,Spur_VL\ns,deg\n0,1\n1,2\n")
    with pytest.raises(MeasurementFileError) as info:
        read_measurement(path)
    assert "channel_map_spmm.csv" in info.value.expected and "Zeit, Spur_VL" in info.value.got
