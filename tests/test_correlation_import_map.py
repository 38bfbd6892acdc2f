"""The channel map: its CSV format and errors (file, row, column), the shipped SPMM map's coverage of
what a physical rig measures, and the same map on a workbook's ``Channel map`` sheet."""

from __future__ import annotations

import csv
import pickle
from pathlib import Path

import pytest
from openpyxl import Workbook

from kcengine import CHANNELS
from kcengine.correlation import (
    ChannelMapError,
    load_channel_map,
    read_channel_map_csv,
    read_channel_map_sheet,
    spmm_channel_map,
    spmm_map_path,
    workbook_channel_map,
)
from kcengine.errors import KcrigError

REPO = Path(__file__).resolve().parents[1]
HEADER = "measured_name,measured_unit,kcrig_channel,sign,offset,note\n"


def _map(tmp_path: Path, body: str, header: str = HEADER, name: str = "map.csv") -> Path:
    path = tmp_path / name
    path.write_text(header + body, encoding="utf-8")
    return path


def _error(path: Path) -> ChannelMapError:
    with pytest.raises(ChannelMapError) as info:
        read_channel_map_csv(path)
    return info.value


# ---------------------------------------------------------------------------------------------- format
def test_a_map_reads_its_rows(tmp_path):
    path = _map(
        tmp_path,
        "# a comment line\n"
        "Time,ms,time,,,\n"
        "ToeL,rad,FL toe,-1,0.002,flipped\n"
        "\n"
        "ZL,,3,,,unit from the file\n"
        "Extra,V,ignore,,,not wanted\n",
    )
    cmap = read_channel_map_csv(path)
    assert len(cmap) == 4
    time, toe, z, extra = cmap
    assert (time.role, time.channel, time.measured_unit, time.row) == ("time", None, "ms", 3)
    assert (toe.channel, toe.sign, toe.offset, toe.note, toe.row) == (CHANNELS.lookup(4), -1.0, 0.002, "flipped", 4)
    assert (z.channel.name, z.measured_unit, z.sign, z.offset) == ("FL wheel centre z", "", 1.0, 0.0)
    assert (extra.role, extra.channel) == ("ignore", None)
    assert cmap.find("toel") is toe and cmap.find(" ToeL ") is toe and cmap.find("nothing") is None
    assert cmap.channels == (CHANNELS.lookup(3), CHANNELS.lookup(4))
    assert cmap.time_entries == (time,)


def test_headers_ignore_case_spaces_and_order(tmp_path):
    path = _map(tmp_path, "FL toe,ToeL,deg\n", header="KCRIG Channel,Measured Name,measured-unit\n")
    (entry,) = read_channel_map_csv(path)
    assert (entry.measured_name, entry.channel.number, entry.measured_unit) == ("ToeL", 4, "deg")


def test_two_spellings_may_feed_one_kcrig_channel(tmp_path):
    path = _map(tmp_path, "FrontLHwheelcamberdeg,deg,FL camber,,,\nFrontLHwheelcamberindeg,deg,5,,,\n")
    cmap = read_channel_map_csv(path)
    assert cmap.entries_for(CHANNELS.lookup(5)) == tuple(cmap)


def test_a_map_converts_sign_offset_and_unit():
    import numpy as np

    from kcengine.correlation.units import parse_unit

    entry = next(e for e in spmm_channel_map() if e.measured_name == "FrontLHwheeltoeindeg")
    flipped = type(entry)(entry.measured_name, "rad", "channel", entry.channel, -1.0, 0.01, "", 1)
    values = np.array([0.01, 0.02, -0.5])
    expected = -(values - 0.01) * 180.0 / np.pi
    assert np.allclose(flipped.convert(values, parse_unit("rad")), expected, rtol=1e-15)


# ---------------------------------------------------------------------------------------------- errors
@pytest.mark.parametrize(
    ("body", "row", "column", "says"),
    [
        ("ToeL,furlong,FL toe,,,\n", 2, "measured_unit", "furlong"),
        ("ToeL,mm,FL toe,,,\n", 2, "measured_unit", "angle"),  # a length for a toe angle
        ("Time,deg,time,,,\n", 2, "measured_unit", "time"),
        ("ToeL,deg,FL tow,,,\n", 2, "kcrig_channel", "'FL toe' (4)"),  # close matches offered
        ("ToeL,deg,999,,,\n", 2, "kcrig_channel", "'999'"),
        ("ToeL,deg,,,,\n", 2, "kcrig_channel", "blank"),
        ("ToeL,deg,FL toe,2,,\n", 2, "sign", "'2'"),
        ("ToeL,deg,FL toe,,abc,\n", 2, "offset", "'abc'"),
        ("ToeL,deg,FL toe,,inf,\n", 2, "offset", "'inf'"),
        (",deg,FL toe,,,\n", 2, "measured_name", "blank"),
    ],
)
def test_a_bad_cell_names_file_row_and_column(tmp_path, body, row, column, says):
    err = _error(_map(tmp_path, body))
    assert (err.row, err.column, err.sheet) == (row, column, None)
    assert err.source == str(tmp_path / "map.csv")
    text = str(err)
    assert f"row {row}" in text and f"column '{column}'" in text and says in text
    assert isinstance(err, KcrigError) and isinstance(err, ValueError)


def test_a_duplicate_row_names_both_rows(tmp_path):
    err = _error(_map(tmp_path, "ToeL,deg,FL toe,,,\nCamberL,deg,FL camber,,,\ntoel,rad,FR toe,,,\n"))
    assert (err.row, err.column) == (4, "measured_name")
    assert "row 2" in str(err) and "'ToeL'" in str(err) and "'toel'" in str(err)


def test_header_problems_are_named(tmp_path):
    err = _error(_map(tmp_path, "ToeL,deg\n", header="measured_name,measured_unit\n"))
    assert (err.row, err.column) == (1, "kcrig_channel")
    err = _error(_map(tmp_path, "ToeL,deg,FL toe,x\n", header="measured_name,measured_unit,kcrig_channel,scale\n"))
    assert (err.row, err.column) == (1, "scale")
    assert "sign" in err.expected
    err = _error(_map(tmp_path, "", header="# only comments\n"))
    assert err.row is None and "header" in err.expected
    err = _error(_map(tmp_path, ""))
    assert err.row == 1 and "one row per measured channel" in err.expected


def test_a_missing_map_file_is_named(tmp_path):
    err = _error(tmp_path / "nope.csv")
    assert "nope.csv" in str(err) and "no such file" in str(err)


def test_the_error_pickles_with_its_fields():
    err = ChannelMapError("m.xlsx", "Channel map", 7, "sign", "1 or -1", "'2'")
    back = pickle.loads(pickle.dumps(err))
    assert (back.source, back.sheet, back.row, back.column, back.expected, back.got) == (
        "m.xlsx", "Channel map", 7, "sign", "1 or -1", "'2'"
    )
    assert str(back) == str(err) == "channel map 'm.xlsx', sheet 'Channel map', row 7, column 'sign': expected 1 or -1, got '2'"


# ---------------------------------------------------------------------------------------------- the SPMM map
def _measured_by_a_physical_rig() -> list[str]:
    """The kcrig channels a physical rig measures (issue 11), by channel-table name."""
    names = []
    for corner in ("FL", "FR", "RL", "RR"):
        names += [f"{corner} wheel centre {axis}" for axis in "xyz"]
        names += [f"{corner} toe", f"{corner} camber", f"{corner} wheel travel"]
        names += [f"{corner} {q}{axis}" for q in "FM" for axis in "xyz"]
    names += ["table z", "table roll", "table pitch", "body roll", "handwheel angle", "handwheel torque", "rack travel"]
    return names


def test_the_spmm_map_covers_what_a_physical_rig_measures():
    assert spmm_map_path() == REPO / "workbooks" / "channel_map_spmm.csv"
    cmap = spmm_channel_map()
    mapped = {ch.name for ch in cmap.channels}
    absent = [name for name in _measured_by_a_physical_rig() if CHANNELS.lookup(name).name not in mapped]
    assert not absent
    # each kcrig channel once in the shipped map, each measured name once (the loader checks names)
    numbers = [e.channel.number for e in cmap if e.channel is not None]
    assert len(numbers) == len(set(numbers))
    assert len(cmap.time_entries) == 1


def test_the_spmm_map_knows_the_names_of_the_issue():
    cmap = spmm_channel_map()
    expected = {
        "FrontLHwheeltoeindeg": "FL toe",
        "FrontLHwheelcentreXdispmm": "FL wheel centre x",
        "BodyRollAngledeg": "body roll",
        "CentreTableZDisplacementmm": "table z",
        "RearRHwheelForceZN": "RR Fz",
        "FRHwheeltobodyZdisplacementmm": "FR wheel travel",
        "steeringwheelpositiondeg": "handwheel angle",
    }
    for measured, kcrig in expected.items():
        entry = cmap.find(measured)
        assert entry is not None and entry.channel.name == kcrig, measured
        assert entry.sign == 1.0 and entry.offset == 0.0


def test_every_spmm_row_has_a_unit_of_its_channels_kind():
    from kcengine.correlation.units import conversion

    for entry in spmm_channel_map():
        if entry.role != "ignore":
            assert entry.measured_unit, entry.measured_name  # MATLAB files carry no units
            conversion(entry.measured_unit, entry.target_unit, entry.measured_name)


# ---------------------------------------------------------------------------------------------- the sheet
def _sheet_book(path: Path, rows: list[list[object]], title: str = "Channel map") -> Path:
    wb = Workbook()
    wb.active.title = "Tests"
    ws = wb.create_sheet(title)
    for row in rows:
        ws.append(row)
    wb.save(path)
    return path


def test_the_channel_map_sheet_reads_as_the_csv_does(tmp_path):
    with spmm_map_path().open(newline="", encoding="utf-8") as f:
        rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    header = ["Measured name", "Measured unit", "kcrig channel", "Sign", "Offset", "Note"]
    body: list[list[object]] = []
    for name, unit, target, sign, offset, note in rows[1:]:
        # as a person types them in Excel: numbers as numbers, channel numbers for some rows
        number = CHANNELS.lookup(target).number if target not in ("time", "ignore") else None
        body.append([name, unit, number if number and number % 2 else target,
                     float(sign) if sign else None, float(offset) if offset else None, note or None])
    book = _sheet_book(tmp_path / "book.xlsx", [header, *body])
    sheet_map = read_channel_map_sheet(book)
    assert [e.measured_name for e in workbook_channel_map(book)] == [e.measured_name for e in sheet_map]
    assert load_channel_map(book).label == f"{book} [Channel map]"
    csv_map = spmm_channel_map()
    strip = [(e.measured_name, e.measured_unit, e.role, e.channel, e.sign, e.offset, e.note) for e in csv_map]
    assert [(e.measured_name, e.measured_unit, e.role, e.channel, e.sign, e.offset, e.note) for e in sheet_map] == strip
    assert [e.row for e in sheet_map] == list(range(2, len(body) + 2))


def test_a_bad_sheet_cell_names_sheet_row_and_column(tmp_path):
    header = ["Measured name", "Measured unit", "kcrig channel", "Sign"]
    book = _sheet_book(tmp_path / "book.xlsx", [header, ["ToeL", "deg", 4, 1], ["ToeR", "deg", 34, 3]])
    with pytest.raises(ChannelMapError) as info:
        read_channel_map_sheet(book)
    err = info.value
    assert (err.sheet, err.row, err.column) == ("Channel map", 3, "sign")
    assert "sheet 'Channel map', row 3, column 'sign'" in str(err)


def test_a_book_without_the_sheet_lists_its_sheets(tmp_path):
    book = _sheet_book(tmp_path / "book.xlsx", [["x"]], title="Other")
    with pytest.raises(ChannelMapError) as info:
        read_channel_map_sheet(book)
    assert "'Channel map'" in str(info.value) and "'Other'" in str(info.value)
    assert workbook_channel_map(book) is None  # a book without a map: the caller picks another
    (tmp_path / "broken.xlsx").write_bytes(b"not a zip")
    with pytest.raises(ChannelMapError, match="an .xlsx workbook"):
        read_channel_map_sheet(tmp_path / "broken.xlsx")


def test_the_example_map_of_the_docs_does_what_the_docs_say(tmp_path):
    import numpy as np

    from kcengine.correlation import read_measurement

    text = (REPO / "docs" / "correlation.md").read_text(encoding="utf-8")
    block = text.split("```\nmeasured_name,measured_unit", 1)[1].split("```", 1)[0]
    cmap = _map(tmp_path, block.split("\n", 1)[1])
    measurement = tmp_path / "m.csv"
    measurement.write_text(
        "Time,FrontLHwheeltoeindeg,FrontLHwheelcamberdeg,FrontLHwheelForceZN,FLHForceRollCentreHeightmm\n"
        "s,deg,deg,kN,mm\n0,0.05,1.5,3.7,120\n0.01,0.15,-0.5,3.8,121\n",
        encoding="utf-8",
    )
    m = read_measurement(measurement, cmap)
    np.testing.assert_allclose(m.result.get_channel("FL toe"), [0.0, 0.1], atol=1e-12)  # sensor zero 0.05
    np.testing.assert_allclose(m.result.get_channel("FL camber"), [-1.5, 0.5])  # counted + inward
    np.testing.assert_allclose(m.result.get_channel("FL Fz"), [3700.0, 3800.0])  # exported in kN
    assert m.ignored == ("FLHForceRollCentreHeightmm",)
    assert m.missing == (CHANNELS.lookup("FL wheel centre x"),)
