"""Result files (XML, MATLAB .mat, ASAM MDF4, CSV): exact round trips, layouts, atomic writes, errors."""

from __future__ import annotations

import json
import math
import os
import pickle
import time as _time
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest
import scipy.io

from kcengine import CHANNELS, FmuError, KCResult, KcrigError, VirtualKCTestRig
from kcengine.analysis.metrics import bounce_metrics
from kcengine.plan.standard import bounce_schedule
from kcengine.results import files as resultfiles
from kcengine.results.files import ResultFileError
from kcengine.results.formats import csv as csv_format
from kcengine.results.formats import mat as mat_format
from kcengine.results.formats import mdf_blocks
from kcengine.results.formats import xml as xml_format
from kcengine.results.formats.common import software_version
from kcengine.results.formats.csv import write_csv
from kcengine.results.formats.mat import read_mat, write_mat
from kcengine.results.formats.mdf import read_mdf, write_mdf
from kcengine.results.formats.xml import read_xml, write_xml
from kcengine.variables import default_fmu_path

FORMATS = {
    "xml": (write_xml, read_xml),
    "mat": (write_mat, read_mat),
    "mf4": (write_mdf, read_mdf),
}


# ---------------------------------------------------------------------- results to write
def _bits(values) -> np.ndarray:
    return np.asarray(values, dtype=np.float64).view(np.uint64)


@pytest.fixture(scope="module")
def synthetic() -> KCResult:
    """Every kind of double (signed zero, NaN, infinities, subnormal, extremes) and odd metadata."""
    rng = np.random.default_rng(4)
    n = 37
    t = 0.5 + np.arange(n) / 300.0
    special = np.array([-0.0, math.nan, math.inf, -math.inf, 5e-324, 1.7976931348623157e308, math.pi])
    toe = rng.normal(size=n) * 1e-3
    toe[: special.size] = special
    base = KCResult.from_channels(
        t,
        {
            "FL toe": toe,
            10: 3000.0 + rng.normal(size=n),
            "FrontLHwheelcentreYinmm": rng.normal(size=n) / 3.0,
            "RR.camber": -rng.random(n),
            "body z": 1e-17 * rng.normal(size=n),
            "solver iterations": np.arange(n, dtype=float),
        },
        phases={"settle": (0.5, 0.55), "bounce": (0.55, 0.5 + (n - 1) / 300.0)},
        setup_offsets={"FL Fz": 3001.0 / 3.0, "FL wheel centre y": math.nan},
        vehicle_name='Test car é ✓ <&> "quoted"',
        metadata={
            "schedule": "bounce",
            "test_name": "Bounce in phase",
            "test_no": "3.3.1",
            "date": "2026-01-02T03:04:05+00:00",
            "fmu_version": "0.1.0",
            "fmu_guid": "{12345678-aaaa-bbbb-cccc-1234567890ab}",
            "sample_rate": 300.0,
            "setup_sample": None,
            "count": 7,
            "flag": True,
            "ratio": 0.1 + 0.2,
            "parameters": {"solver_tolerance": 1e-9, "list": [1, 2.5, "x"]},
            "note": 'line 1\nline 2\ttab <xml> & "json"',
        },
    )
    return KCResult(
        base.time,
        np.column_stack([base.get_channel(ch.number) for ch in base.channels]),
        base.channels,
        setup_offsets=base.setup_offsets,
        phases=base.phases,
        vehicle_name=base.vehicle_name,
        metadata=base.metadata,
        log=["[OK] set-up locked at t = 0.51 s", "", "  indented <warning> & more"],
        inputs={"table_z": 0.05 * np.sin(t), "coord_system_set": (t > 0.51).astype(float)},
    )


@pytest.fixture(scope="module")
def real() -> KCResult:
    """A bounce test on the real FMU (fmu/build/VirtualKCRig.fmu), inputs recorded.

    Others may be rebuilding the FMU while the suite runs, so a missing or half-written file is
    retried for up to a minute before the test fails (never skips).
    """
    path = default_fmu_path()
    problem = "missing"
    for _ in range(30):
        if path.is_file():
            try:
                with VirtualKCTestRig() as rig:
                    return rig.run(bounce_schedule(period_s=2.0), record_inputs=True)
            except (FmuError, OSError, zipfile.BadZipFile) as exc:
                problem = str(exc)
        _time.sleep(2.0)
    pytest.fail(f"{path} not usable ({problem}): build it with '.venv/bin/python fmu/build.py'")


def assert_same(back: KCResult, result: KCResult) -> None:
    """Equal results: time and every channel bit for bit, table, offsets, header, metadata, log, inputs."""
    assert type(back) is type(result)
    np.testing.assert_array_equal(_bits(back.time), _bits(result.time))
    assert back.channels == result.channels  # numbers, names, rig names, units, descriptions
    for ch in result.channels:
        np.testing.assert_array_equal(
            _bits(back.get_channel(ch.number)), _bits(result.get_channel(ch.number))
        )
    assert back.setup_offsets.keys() == result.setup_offsets.keys()
    for name, value in result.setup_offsets.items():
        assert _bits(back.setup_offsets[name]) == _bits(value)
    assert dict(back.phases) == dict(result.phases)
    assert back.vehicle_name == result.vehicle_name
    assert json.dumps(back.metadata, sort_keys=True) == json.dumps(
        result.metadata, sort_keys=True
    )  # types, NaN
    assert back.log == result.log
    assert list(back.inputs) == list(result.inputs)
    for name, values in result.inputs.items():
        np.testing.assert_array_equal(_bits(back.inputs[name]), _bits(values))


# ---------------------------------------------------------------------- exact round trips
@pytest.mark.parametrize("fmt", FORMATS)
def test_round_trip_is_bit_exact(fmt, synthetic, tmp_path):
    save, load = FORMATS[fmt]
    path = save(synthetic, tmp_path / f"r.{fmt}")
    assert path == tmp_path / f"r.{fmt}"
    assert_same(load(path), synthetic)


@pytest.mark.parametrize("fmt", FORMATS)
def test_round_trip_of_a_real_run_is_bit_exact(fmt, real, tmp_path):
    assert len(real.channels) > 100 and len(real) > 100 and real.inputs and real.setup_offsets
    save, load = FORMATS[fmt]
    back = load(save(real, tmp_path / "sub" / f"bounce.{fmt}"))
    assert_same(back, real)
    np.testing.assert_array_equal(back.get_channel("FR toe"), real.get_channel(34))
    assert bounce_metrics(back).equals(bounce_metrics(real))


@pytest.mark.parametrize("fmt", FORMATS)
def test_round_trip_of_empty_results(fmt, tmp_path):
    save, load = FORMATS[fmt]
    no_samples = KCResult.from_channels([], {"FL toe": [], "FL Fz": []}, setup_offsets={"FL Fz": 1.5})
    assert_same(load(save(no_samples, tmp_path / f"a.{fmt}")), no_samples)
    no_channels = KCResult.from_channels([0.0, 0.5], {})
    if fmt == "mf4":
        with pytest.raises(ResultFileError, match="at least one channel"):
            save(no_channels, tmp_path / f"b.{fmt}")
        assert not (tmp_path / f"b.{fmt}").exists()
    else:
        assert_same(load(save(no_channels, tmp_path / f"b.{fmt}")), no_channels)


@pytest.mark.parametrize("suffix", [".xml", ".mat", ".mf4", ".XML"])
def test_save_and_load_dispatch_on_the_suffix(suffix, synthetic, tmp_path):
    path = resultfiles.save(synthetic, tmp_path / f"r{suffix}")
    assert path.is_file()
    assert_same(resultfiles.load(path), synthetic)


def test_csv_through_save_and_load(real, tmp_path):
    """CSV is write_csv/read_csv: channels, numbers, units, offsets and phases come back, and the
    data bit for bit (17 significant digits); text metadata stays text ("4.1" is not a number)."""
    short = KCResult.from_channels(
        [0.0, 0.25, 0.5],
        {"FL toe": [0.125, -0.0, 1e-3], 10: [3000.5, 3001.0, 2999.75]},
        phases={"bounce": (0.0, 0.5)},
        setup_offsets={"FL Fz": 3000.25},
        vehicle_name="car",
        metadata={"vehicle": "car", "schedule": "bounce", "sample_rate": 4.0, "test_no": "4.1"},
    )
    assert_same(resultfiles.load(resultfiles.save(short, tmp_path / "short.csv")), short)
    back = resultfiles.load(resultfiles.save(real, tmp_path / "real.csv"))
    assert back.channels == real.channels
    np.testing.assert_array_equal(_bits(back.time), _bits(real.time))
    for ch in real.channels:
        np.testing.assert_array_equal(_bits(back.get_channel(ch.number)), _bits(real.get_channel(ch.number)))
    assert back.setup_offsets.keys() == real.setup_offsets.keys()
    for name, value in real.setup_offsets.items():
        assert _bits(back.setup_offsets[name]) == _bits(value)
    assert back.phases == real.phases and back.vehicle_name == real.vehicle_name


def test_unknown_suffix_is_an_error_listing_the_formats(synthetic, tmp_path):
    for name in ("r.txt", "r"):
        with pytest.raises(ResultFileError) as info:
            resultfiles.save(synthetic, tmp_path / name)
        assert all(s in str(info.value) for s in (".xml", ".csv", ".mat", ".mf4"))
        with pytest.raises(ResultFileError):
            resultfiles.load(tmp_path / name)
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------- layouts
def test_xml_layout(synthetic, tmp_path):
    root = ET.parse(write_xml(synthetic, tmp_path / "r.xml")).getroot()
    assert (root.tag, root.get("format"), root.get("version")) == ("kcrigResult", "kcrig result", "1")
    header = root.find("header")
    assert header.findtext("vehicle") == synthetic.vehicle_name
    assert header.find("test").attrib == {"name": "Bounce in phase", "number": "3.3.1"}
    assert header.findtext("date") == "2026-01-02T03:04:05+00:00"
    software = header.find("software")
    assert software.get("name") == "kcrig" and software.get("version") == software_version()
    assert header.find("fmu").attrib == {"version": "0.1.0", "guid": "{12345678-aaaa-bbbb-cccc-1234567890ab}"}
    assert header.find("sampleRate").attrib == {"unit": "Hz"} and header.findtext("sampleRate") == "300.0"
    assert root.find("metadata/entry[@key='ratio']").text == "0.30000000000000004"
    assert root.find("phases/phase[@name='bounce']").get("t0") == "0.55"

    table = root.find("channels")
    assert table.get("count") == str(len(synthetic.channels))
    rows = {int(e.get("number")): e.attrib for e in table.findall("channel")}
    assert list(rows) == [ch.number for ch in synthetic.channels]
    assert rows[4] == {
        "number": "4",
        "name": "FL toe",
        "rigName": "FrontLHwheeltoeindeg",
        "unit": "deg",
        "description": CHANNELS.lookup(4).description,
    }  # no set-up offset: no attribute
    assert rows[10]["setupOffset"] == repr(3001.0 / 3.0) and rows[2]["setupOffset"] == "nan"

    data = root.find("data")
    assert data.get("samples") == str(len(synthetic))
    assert data.find("time").get("unit") == "s"
    toe = data.find("values[@channel='4']").text.split()
    assert toe[:7] == [  # the C number text, as in CSV
        "-0", "nan", "inf", "-inf", "5e-324", "1.7976931348623157e+308", "3.141592653589793"]
    assert [line.text or "" for line in root.findall("log/line")] == list(synthetic.log)
    assert [e.get("name") for e in root.findall("inputs/input")] == ["table_z", "coord_system_set"]


def test_minimal_xml_written_to_the_documented_schema_loads(tmp_path):
    """Another tool writing only what docs/result-files.md requires: root, channels, data."""
    path = tmp_path / "other_tool.xml"
    path.write_text(
        '<?xml version="1.0" encoding="utf-8"?>\n'
        '<kcrigResult format="kcrig result" version="1">\n'
        '  <header><vehicle>rig car</vehicle><test name="bounce" number="3.3.1"/>'
        '<sampleRate unit="Hz">2.0</sampleRate></header>\n'
        '  <channels><channel number="4" name="FL toe" unit="deg"/>'
        '<channel number="10" name="FL Fz" unit="N" setupOffset="3000"/></channels>\n'
        '  <data><time>0 0.5 1</time><values channel="10">3000 3001 3002</values>'
        '<values channel="4">0.1\n0.2\t0.3</values></data>\n'
        "</kcrigResult>\n",
        encoding="utf-8",
    )
    back = read_xml(path)
    assert back.vehicle_name == "rig car"
    assert back.metadata == {
        "vehicle": "rig car",
        "test_name": "bounce",
        "test_no": "3.3.1",
        "sample_rate": 2.0,
    }
    assert back.setup_offset("FL Fz") == 3000.0 and back.setup_offset(4) is None
    np.testing.assert_array_equal(back.get_channel("FrontLHwheeltoeindeg"), [0.1, 0.2, 0.3])
    assert [ch.number for ch in back.channels] == [4, 10] and back.phases == {} and back.log == ()


def test_the_xml_example_in_the_docs_loads(tmp_path):
    text = (Path(__file__).resolve().parents[1] / "docs" / "result-files.md").read_text(encoding="utf-8")
    example = text.split("```xml\n", 1)[1].split("```", 1)[0]
    path = tmp_path / "example.xml"
    path.write_text(example, encoding="utf-8")
    back = read_xml(path)
    assert [ch.number for ch in back.channels] == [4, 10] and len(back) == 3
    assert back.setup_offset("FL Fz") == 3739.180595331734 and list(back.inputs) == ["table_z"]
    assert back.metadata["parameters"] == {"solver_tolerance": 1e-9} and back.phases == {"bounce": (0.1, 2.1)}


def test_mat_layout(synthetic, tmp_path):
    path = write_mat(synthetic, tmp_path / "r.mat")
    kinds = {name: (shape, kind) for name, shape, kind in scipy.io.whosmat(path)}
    n = len(synthetic)
    assert kinds["time"] == ((n, 1), "double")
    for ch in synthetic.channels:
        assert kinds[ch.rig_name] == ((n, 1), "double")
    assert {"kcrig_channels", "kcrig_header", "kcrig_inputs"} <= kinds.keys()

    content = scipy.io.loadmat(path, simplify_cells=True)
    np.testing.assert_array_equal(
        _bits(content["FrontLHwheeltoeindeg"]), _bits(synthetic.get_channel("FL toe"))
    )
    table = content["kcrig_channels"]
    assert list(table["number"]) == [ch.number for ch in synthetic.channels]
    assert list(table["rig_name"]) == [ch.rig_name for ch in synthetic.channels]
    assert list(table["unit"]) == [ch.unit for ch in synthetic.channels]
    assert list(table["has_setup_offset"]) == [
        ch.name in synthetic.setup_offsets for ch in synthetic.channels
    ]
    row = [ch.number for ch in synthetic.channels].index(10)
    assert table["setup_offset"][row] == 3001.0 / 3.0
    header = content["kcrig_header"]
    assert header["format"] == "kcrig result" and header["format_version"] == "1"
    assert header["vehicle"] == synthetic.vehicle_name
    assert (header["test_name"], header["test_number"]) == ("Bounce in phase", "3.3.1")
    assert (header["fmu_version"], header["fmu_guid"]) == ("0.1.0", "{12345678-aaaa-bbbb-cccc-1234567890ab}")
    assert header["sample_rate"] == 300.0 and header["date"] == "2026-01-02T03:04:05+00:00"
    assert header["software"] == "kcrig" and header["software_version"] == software_version()
    assert json.loads(header["metadata_json"])["test_no"] == "3.3.1"
    assert list(header["phases"]["name"]) == ["settle", "bounce"]


def test_mdf_layout(synthetic, tmp_path):
    from asammdf import MDF

    path = write_mdf(synthetic, tmp_path / "r.mf4")
    with MDF(path) as mdf:
        assert mdf.version == "4.10"
        assert [g.channel_group.acq_name for g in mdf.groups] == ["kcrig channels", "kcrig inputs"]
        group = mdf.groups[0]
        master = mdf.masters_db[0]
        assert (group.channels[master].name, group.channels[master].unit) == ("time", "s")
        channels = [c for i, c in enumerate(group.channels) if i != master]
        assert [(c.name, c.unit) for c in channels] == [(ch.name, ch.unit) for ch in synthetic.channels]
        fz = ET.fromstring(channels[[ch.number for ch in synthetic.channels].index(10)].comment)
        assert fz.tag == "CNcomment" and fz.findtext("TX") == CHANNELS.lookup(10).description
        props = {e.get("name"): e.text for e in fz.iter("e")}
        assert props == {"number": "10", "rig_name": "FrontLHpadFzinN", "setup_offset": repr(3001.0 / 3.0)}
        toe = mdf.get("FL toe", group=0)
        np.testing.assert_array_equal(_bits(toe.samples), _bits(synthetic.get_channel(4)))
        np.testing.assert_array_equal(_bits(toe.timestamps), _bits(synthetic.time))
        head = {e.get("name"): e.text for e in ET.fromstring(mdf.header.comment).iter("e")}
        assert head["kcrig_format"] == "kcrig result" and head["kcrig_format_version"] == "1"
        assert head["vehicle"] == synthetic.vehicle_name
        assert (head["test_name"], head["test_number"]) == ("Bounce in phase", "3.3.1")
        assert (head["fmu_version"], head["fmu_guid"], head["sample_rate"]) == (
            "0.1.0",
            "{12345678-aaaa-bbbb-cccc-1234567890ab}",
            "300.0",
        )
        assert head["software_version"] == software_version()
        assert mdf.header.start_time.isoformat() == "2026-01-02T03:04:05+00:00"


# ---------------------------------------------------------------------- atomic writes
def _failing(monkeypatch, fmt: str, error: BaseException | None = None) -> None:
    """Make the format's writer fail halfway through, after writing some bytes (``error``, default an
    OSError "disk full (simulated)"; a KeyboardInterrupt stands for Ctrl-C during the write)."""
    error = OSError("disk full (simulated)") if error is None else error

    def partial(target, *_args, **_kwargs):
        name = target if isinstance(target, (str, os.PathLike)) else target.name
        with open(name, "wb") as f:
            f.write(b"half a file")
        raise error

    def partial_rows(time, data):
        yield b"half a file"
        raise error

    if fmt == "xml":
        monkeypatch.setattr(ET.ElementTree, "write", lambda self, f, **kw: partial(f))
        monkeypatch.setattr(xml_format, "_write_samples", lambda f, *a, **kw: partial(f))
    elif fmt == "mat":
        monkeypatch.setattr(mat_format, "write_variables", lambda f, *a: partial(f))
    elif fmt == "mf4":
        monkeypatch.setattr(mdf_blocks, "_write_records", lambda f, *a: partial(f))
    else:
        monkeypatch.setattr(csv_format, "_data_rows", partial_rows)


@pytest.mark.parametrize("fmt", ["xml", "mat", "mf4", "csv"])
def test_a_failed_write_leaves_no_file_and_keeps_the_old_one(fmt, synthetic, tmp_path, monkeypatch):
    old = tmp_path / f"old.{fmt}"
    old.write_bytes(b"previous result")
    new = tmp_path / f"new.{fmt}"
    _failing(monkeypatch, fmt)
    for path in (old, new):
        with pytest.raises(OSError, match="simulated"):
            resultfiles.save(synthetic, path)
    assert old.read_bytes() == b"previous result"
    assert sorted(p.name for p in tmp_path.iterdir()) == [old.name]  # no new file, no temporary left


_WRITERS = {"csv": write_csv, "xml": write_xml, "mat": write_mat, "mf4": write_mdf}


@pytest.mark.parametrize("error", [OSError("disk full (simulated)"), KeyboardInterrupt()],
                         ids=["failed", "interrupted"])
@pytest.mark.parametrize("fmt", sorted(_WRITERS))
def test_every_writer_is_atomic_by_itself(fmt, error, synthetic, tmp_path, monkeypatch):
    """Each format's own writer (not only ``save``) leaves an existing file byte for byte as it was when
    the write fails or is interrupted halfway, and no temporary file; the same writer then replaces it
    with a file that reads back."""
    path = tmp_path / f"r.{fmt}"
    path.write_bytes(b"previous result")
    with monkeypatch.context() as patch:
        _failing(patch, fmt, error)
        with pytest.raises(type(error)):
            _WRITERS[fmt](synthetic, path)
    assert path.read_bytes() == b"previous result"
    assert [p.name for p in tmp_path.iterdir()] == [path.name]
    _WRITERS[fmt](synthetic, path)
    assert [p.name for p in tmp_path.iterdir()] == [path.name]
    np.testing.assert_array_equal(resultfiles.load(path).data, synthetic.data)


def test_a_refused_xml_write_leaves_nothing(synthetic, tmp_path):
    bad = KCResult.from_channels([0.0], {"FL toe": [0.0]}, vehicle_name="car\x07")
    with pytest.raises(ResultFileError, match="U\\+0007"):
        write_xml(bad, tmp_path / "r.xml")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("fmt", FORMATS)
def test_written_files_get_ordinary_permissions(fmt, synthetic, tmp_path):
    umask = os.umask(0o022)
    os.umask(umask)
    path = resultfiles.save(synthetic, tmp_path / f"r.{fmt}")
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask
    path = resultfiles.save(synthetic, path)  # overwrite in place
    assert sorted(p.name for p in tmp_path.iterdir()) == [path.name]


# ---------------------------------------------------------------------- bad input
@pytest.mark.filterwarnings("ignore:loadtxt. input contained no data")
@pytest.mark.parametrize("fmt", ["xml", "mat", "mf4", "csv"])
def test_a_file_that_is_not_a_result(fmt, tmp_path):
    path = tmp_path / f"junk.{fmt}"
    path.write_bytes(b"this is not a kcrig result\n")
    with pytest.raises(ResultFileError) as info:
        resultfiles.load(path)
    assert str(path) in str(info.value) and "kcrig" in str(info.value)
    with pytest.raises(FileNotFoundError, match="missing"):
        resultfiles.load(tmp_path / f"missing.{fmt}")


def test_well_formed_files_of_other_tools_are_refused(tmp_path):
    from asammdf import MDF, Signal

    xml = tmp_path / "other.xml"
    xml.write_text("<measurement><x>1</x></measurement>")
    with pytest.raises(ResultFileError, match="kcrigResult"):
        read_xml(xml)
    mat = tmp_path / "other.mat"
    scipy.io.savemat(mat, {"FrontLHwheeltoeindeg": np.zeros(3), "time": np.arange(3.0)})
    with pytest.raises(ResultFileError, match="kcrig_header") as info:
        read_mat(mat)
    assert str(mat) in str(info.value)
    mf4 = tmp_path / "other.mf4"
    with MDF(version="4.10") as mdf:
        mdf.append([Signal(np.zeros(3), np.arange(3.0), name="FL toe", unit="deg")])
        mdf.save(mf4, overwrite=True)
    with pytest.raises(ResultFileError, match="kcrig_format"):
        read_mdf(mf4)


def test_a_missing_channel_table_is_named(synthetic, tmp_path):
    xml = write_xml(synthetic, tmp_path / "r.xml")
    root = ET.parse(xml).getroot()
    root.remove(root.find("channels"))
    ET.ElementTree(root).write(xml)
    with pytest.raises(ResultFileError, match="channel table") as info:
        read_xml(xml)
    assert str(xml) in str(info.value)

    mat = write_mat(synthetic, tmp_path / "r.mat")
    content = {
        k: v for k, v in scipy.io.loadmat(mat).items() if not k.startswith("__") and k != "kcrig_channels"
    }
    scipy.io.savemat(mat, content)
    with pytest.raises(ResultFileError, match="channel table") as info:
        read_mat(mat)
    assert str(mat) in str(info.value)


def test_xml_contents_are_checked(synthetic, tmp_path):
    good = write_xml(synthetic, tmp_path / "good.xml").read_text(encoding="utf-8")

    def load_edited(old: str, new: str) -> ResultFileError:
        path = tmp_path / "edited.xml"
        assert old in good
        path.write_text(good.replace(old, new, 1), encoding="utf-8")
        with pytest.raises(ResultFileError) as info:
            read_xml(path)
        assert str(path) in str(info.value)
        return info.value

    error = load_edited('name="FL toe"', 'name="FL tie"')
    assert "'FL toe'" in error.expected and "'FL tie'" in error.got
    assert "the table does not have" in load_edited('number="4"', 'number="30"').got
    error = load_edited('unit="N"', 'unit="kN"')
    assert "'N'" in error.expected and error.got == "'kN'"
    assert "values of channel 4" in load_edited('<values channel="4">-0 ', '<values channel="4">').expected
    assert 'values channel="10"' in load_edited('<values channel="10">', '<values channel="99">').expected
    assert "numbers" in load_edited("5e-324", "five").expected
    assert "version 1" in load_edited('version="1"', 'version="2"').expected
    assert "XML" in load_edited("</kcrigResult>", "").got


def test_result_file_error_fields_and_pickling():
    error = ResultFileError("r.xml", "a channel table", "none")
    assert isinstance(error, KcrigError) and isinstance(error, ValueError)
    assert str(error) == "result file 'r.xml': expected a channel table, got none"
    again = pickle.loads(pickle.dumps(error))
    assert (again.path, again.expected, again.got, str(again)) == (
        "r.xml",
        "a channel table",
        "none",
        str(error),
    )


def test_readers_build_the_result_class_they_are_given(synthetic, tmp_path):
    class MyResult(KCResult):
        pass

    for fmt, (save, load) in FORMATS.items():
        path = save(synthetic, tmp_path / f"r.{fmt}")
        assert type(load(path, MyResult)) is MyResult
    assert Path(tmp_path / "r.xml").is_file()


# ---------------------------------------------------------------------- every format, a real run with special values
@pytest.fixture(scope="module")
def real_special(real) -> KCResult:
    """The real run with NaN, infinities, -0.0 and subnormals written into some channels, and a
    channel that is -0.0 throughout; the run's own constant channels (switches, locked set-up
    values) stay as they are."""
    data = np.array(real.data)
    specials = [math.nan, math.inf, -math.inf, -0.0, 5e-324, -2.2250738585072014e-308 / 3, 1e-310]
    for j, value in enumerate(specials):
        data[j * 7 : j * 7 + 3, 3 + j] = value
    data[:, 20] = -0.0
    return KCResult(real.time, data, real.channels, setup_offsets=real.setup_offsets, phases=real.phases,
                    vehicle_name=real.vehicle_name, metadata=real.metadata, log=real.log, inputs=real.inputs)


@pytest.mark.parametrize("fmt", ["csv", *FORMATS])
def test_every_format_round_trips_a_real_run_with_special_values(fmt, real_special, tmp_path):
    """Bit for bit, constant channels included (none is dropped or changed on the way)."""
    constant = np.all(real_special.data == real_special.data[:1], axis=0)
    assert constant.sum() >= 10  # a real run has many constant channels: switches, set-up values
    back = resultfiles.load(resultfiles.save(real_special, tmp_path / f"special.{fmt}"))
    if fmt != "csv":  # CSV carries no log and no recorded inputs; the rest is checked below
        assert_same(back, real_special)
    assert back.channels == real_special.channels
    np.testing.assert_array_equal(_bits(back.data), _bits(real_special.data))
    np.testing.assert_array_equal(_bits(back.time), _bits(real_special.time))


def _csv_samples(path: Path) -> tuple[list[str], list[str], list[list[str]]]:
    """The names row, the units row and the data rows of a CSV result, by the csv module alone."""
    import csv

    with path.open(newline="", encoding="utf-8") as f:
        rows = [row for row in csv.reader(f) if row and not row[0].startswith("#")]
    return rows[0], rows[1], rows[2:]


@pytest.mark.parametrize("native_writer", [True, False], ids=["C writer", "Python writer"])
def test_csv_text_reads_back_exactly_with_pythons_float(native_writer, real_special, tmp_path, monkeypatch):
    """Every sample's text in the CSV gives the same double through float() (independent of the
    package's reader), with the names and units rows; the same with the Python fallback writer
    (when the C library cannot be built)."""
    from kcengine import native

    if not native_writer:
        monkeypatch.setattr(native, "load", lambda: None)
    path = resultfiles.save(real_special, tmp_path / "special.csv")
    names, units, rows = _csv_samples(path)
    assert names == ["time", *(ch.name for ch in real_special.channels)]
    assert units == ["s", *(ch.unit for ch in real_special.channels)]
    table = np.column_stack([real_special.time, real_special.data])
    assert len(rows) == table.shape[0] and all(len(row) == table.shape[1] for row in rows)
    back = np.array([[float(text) for text in row] for row in rows])
    np.testing.assert_array_equal(_bits(back), _bits(table))


@pytest.mark.parametrize("native_writer", [True, False], ids=["C writer", "Python writer"])
def test_xml_numbers_read_back_exactly_with_pythons_float(native_writer, real_special, tmp_path, monkeypatch):
    """Each <values> of the XML file: the channel's samples, ten a line, each text giving the same
    double through float() (the C number text of the CSV writer, or repr when the C library cannot
    be built)."""
    from xml.etree import ElementTree as ET

    from kcengine import native

    if not native_writer:
        monkeypatch.setattr(native, "load", lambda: None)
    root = ET.parse(resultfiles.save(real_special, tmp_path / "special.xml")).getroot()
    for k, ch in enumerate(real_special.channels):
        lines = root.find(f"data/values[@channel='{ch.number}']").text.split("\n")
        assert [len(line.split(" ")) for line in lines[:-1]] == [10] * (len(lines) - 1)
        back = np.array([float(text) for line in lines for text in line.split(" ")])
        np.testing.assert_array_equal(_bits(back), _bits(real_special.data[:, k]))


def test_xml_numbers_streamed_into_the_document_keep_it_whole(synthetic, tmp_path, monkeypatch):
    """The C writer streams the numbers into the serialized document: lxml (another parser) reads the
    same document as from the Python writer (repr text, set in the tree): every element, attribute
    and text alike, the numbers equal as doubles; the log and metadata (where a placeholder could
    hide) survive."""
    from lxml import etree

    from kcengine import native

    def document(path):
        root = etree.parse(str(path)).getroot()
        out = []
        for el in root.iter():
            text = el.text or ""
            if el.tag in ("time", "values", "input"):
                text = np.array([float(v) for v in text.split()]).view(np.uint64).tolist()
            out.append((el.tag, dict(el.attrib), text, el.tail))
        return out

    cls, args = synthetic.__reduce__()
    with_inputs = cls(*args[:7], [*args[7], "a log line with <, & and ]]>"],
                      {"table_z": np.linspace(0.0, 1e-3, len(synthetic))}, *args[9:])
    fast = write_xml(with_inputs, tmp_path / "c.xml")
    with monkeypatch.context() as patch:
        patch.setattr(native, "load", lambda: None)
        slow = write_xml(with_inputs, tmp_path / "py.xml")
    assert document(fast) == document(slow)
    assert b"\x01" not in fast.read_bytes()
