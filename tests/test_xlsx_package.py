"""The .xlsx package layer: the raw-copying zip writer (read back by zipfile), zip64, parts and
relationships, and the sheet rows' text (C and Python, read back by float())."""

from __future__ import annotations

import io
import re
import zipfile
from pathlib import Path

import numpy as np
import pytest

from kcengine.writeback.xlsx import native_rows, package, rows_text, zipcopy


def _zip(path: Path, members: dict[str, bytes], method: int = zipfile.ZIP_DEFLATED) -> Path:
    with zipfile.ZipFile(path, "w", method) as z:
        for name, data in members.items():
            z.writestr(name, data)
    return path


def test_copy_is_raw_and_new_members_read_back(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    members = {"a.xml": b"<a/>" * 1000, "b/c.bin": rng.bytes(5000), "stored.txt": b"plain"}
    src = _zip(tmp_path / "src.zip", members)
    with zipfile.ZipFile(src) as z, zipfile.ZipFile(_zip(tmp_path / "s2.zip", {"stored.txt": b"plain"},
                                                         zipfile.ZIP_STORED)) as stored:
        out = io.BytesIO()
        w = zipcopy.ZipCopier(out)
        for info in z.infolist()[:2]:
            w.copy(z, info)
        w.copy(stored, stored.getinfo("stored.txt"))
        w.add("new/ünï.xml", b"<new>" + b"x" * 10000 + b"</new>", level=1)
        w.close()
        infos = {i.filename: i for i in z.infolist()}
    with zipfile.ZipFile(out) as z:
        assert z.testzip() is None
        assert z.namelist() == ["a.xml", "b/c.bin", "stored.txt", "new/ünï.xml"]
        for name in ("a.xml", "b/c.bin", "stored.txt"):
            assert z.read(name) == members[name]
        assert z.getinfo("stored.txt").compress_type == zipfile.ZIP_STORED
        assert z.read("new/ünï.xml") == b"<new>" + b"x" * 10000 + b"</new>"
        for name in ("a.xml", "b/c.bin"):  # the stored bytes themselves, not recompressed
            assert z.getinfo(name).compress_size == infos[name].compress_size
            assert z.getinfo(name).CRC == infos[name].CRC


def test_zip64_offsets_and_sizes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # the 4 GiB limit lowered so that every size and offset past a few bytes needs zip64 records
    monkeypatch.setattr(zipcopy, "_LIMIT", 64)
    src = _zip(tmp_path / "src.zip", {"one.txt": b"1" * 300, "two.txt": b"22"})
    out = tmp_path / "out.zip"
    with zipfile.ZipFile(src) as z, open(out, "wb") as f:
        w = zipcopy.ZipCopier(f)
        for info in z.infolist():
            w.copy(z, info)
        w.add("three.txt", b"3" * 500)
        w.close()
    raw = out.read_bytes()
    assert b"PK\x06\x06" in raw and b"PK\x06\x07" in raw  # zip64 end record and locator
    with zipfile.ZipFile(out) as z:
        assert z.testzip() is None
        assert z.read("one.txt") == b"1" * 300 and z.read("two.txt") == b"22" and z.read("three.txt") == b"3" * 500


def test_zip64_member_count(tmp_path: Path) -> None:
    out = tmp_path / "many.zip"
    with open(out, "wb") as f:
        w = zipcopy.ZipCopier(f)
        for k in range(70000):
            w.add_deflated(f"m{k}", b"\x03\x00", 0, 0)  # an empty deflate stream
        w.close()
    with zipfile.ZipFile(out) as z:
        assert len(z.infolist()) == 70000 and z.read("m69999") == b""


def test_a_name_twice_is_refused() -> None:
    w = zipcopy.ZipCopier(io.BytesIO())
    w.add("a", b"1")
    with pytest.raises(ValueError, match="written twice"):
        w.add("a", b"2")


def test_parts_relationships_and_unreferenced_parts(tmp_path: Path) -> None:
    rels = '<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">{}</Relationships>'
    rel = '<Relationship Id="{}" Type="t/{}" Target="{}"/>'
    types = ('<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">'
             '<Default Extension="xml" ContentType="application/xml"/>'
             '<Override PartName="/xl/drawings/drawing1.xml" ContentType="d"/>'
             '<Override PartName="/xl/charts/chart1.xml" ContentType="c"/></Types>')
    src = _zip(tmp_path / "p.zip", {
        "[Content_Types].xml": types.encode(),
        "xl/worksheets/sheet1.xml": b"<s/>",
        "xl/worksheets/_rels/sheet1.xml.rels": rels.format(rel.format("rId1", "drawing", "../drawings/drawing1.xml")).encode(),
        "xl/drawings/drawing1.xml": b"<d/>",
        "xl/drawings/_rels/drawing1.xml.rels": rels.format(rel.format("rId1", "chart", "/xl/charts/chart1.xml") +
                                                           rel.format("rId2", "image", "../media/image1.png")).encode(),
        "xl/charts/chart1.xml": b"<c/>",
        "xl/media/image1.png": b"png",
        "xl/media/shared.png": b"png",
    })
    with zipfile.ZipFile(src) as z:
        p = package.Package(z)
        [r] = p.rels("xl/worksheets/sheet1.xml")
        assert r.part == "xl/drawings/drawing1.xml"
        assert [x.part for x in p.rels("xl/drawings/drawing1.xml")] == ["xl/charts/chart1.xml", "xl/media/image1.png"]
        dropped = p.drop_rels("xl/worksheets/sheet1.xml", lambda r: False)
        p.remove_unreferenced(r.part for r in dropped)
        assert p.names() == ["[Content_Types].xml", "xl/worksheets/sheet1.xml", "xl/media/shared.png"]
        rid = p.add_rel("xl/worksheets/sheet1.xml", "t/new", "xl/media/shared.png")
        assert [(x.rid, x.target, x.part) for x in p.rels("xl/worksheets/sheet1.xml")] == [
            (rid, "../media/shared.png", "xl/media/shared.png")]
        out = io.BytesIO()
        p.write(out)
    with zipfile.ZipFile(out) as z:
        assert z.testzip() is None
        text = z.read("[Content_Types].xml").decode()
        assert "drawing1" not in text and "chart1" not in text and 'Extension="xml"' in text


def _float_cells(xml: bytes) -> list[list[tuple[str | None, float]]]:
    """Every row's cells (reference or None, value) as a reader takes them, with float()."""
    rows = []
    for row in re.findall(rb"<row [^>]*>(.*?)</row>", xml):
        cells = re.findall(rb'<c(?: r="([A-Z]+\d+)")?[^>]*><v>([^<]*)</v></c>', row)
        rows.append([(r.decode() or None, float(v)) for r, v in cells])
    return rows


def _positions(rows: list[list[tuple[str | None, float]]], row0: int, width: int) -> np.ndarray:
    got = np.full((len(rows), width), np.nan)
    for i, cells in enumerate(rows):
        col = 0
        for ref, value in cells:
            if ref is not None:
                letters = re.match(r"[A-Z]+", ref).group()
                assert int(ref[len(letters):]) == row0 + i
                col = sum((ord(ch) - 64) * 26 ** k for k, ch in enumerate(reversed(letters)))
            else:
                col += 1
            got[i, col - 2] = value  # the block starts in column B
    return got


@pytest.mark.parametrize("native", [True, False])
def test_number_rows_read_back_bit_for_bit(native: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    if native:
        assert native_rows.load() is not None, "the C sheet-row writer should build here"
    else:
        monkeypatch.setattr(native_rows, "load", lambda: None)
    rng = np.random.default_rng(11)
    data = rng.normal(size=(500, 7)) * 10.0 ** rng.integers(-300, 300, size=(500, 7))
    data[::3, 2] = data[0, 2]  # repeats: copied text
    data[5] = [np.nan, -0.0, 0.0, 5e-324, np.inf, -np.inf, 1.7976931348623157e308]
    data[6] = np.nan
    xml = b"".join(bytes(c) for c in rows_text.number_rows(data, 10, 2, xf=3))
    assert xml.count(b'<row r="') == 500 and b' s="3"' in xml
    rows = _float_cells(xml)
    got = _positions(rows, 10, 7)
    finite = np.isfinite(data)
    assert np.array_equal(np.isnan(got), ~finite)
    assert np.array_equal(got[finite].view(np.uint64), data[finite].view(np.uint64))
    assert b"<v>-0.0</v>" in xml and b"nan" not in xml and b"inf" not in xml


@pytest.mark.parametrize("all_refs", [False, True])
def test_c_and_python_rows_agree_in_value(monkeypatch: pytest.MonkeyPatch, all_refs: bool) -> None:
    data = np.array([[0.1, 2.0, 1e-7, 123456.75], [np.nan, 3.5, 3.5, -1e22]])
    c_text = b"".join(bytes(c) for c in rows_text.number_rows(data, 1, 1, all_refs=all_refs))
    monkeypatch.setattr(native_rows, "load", lambda: None)
    py_text = b"".join(bytes(c) for c in rows_text.number_rows(data, 1, 1, all_refs=all_refs))
    assert _float_cells(c_text) == _float_cells(py_text)
    refs = [ref is not None for row in _float_cells(c_text) for ref, _ in row]
    assert all(refs) if all_refs else refs == [False, False, False, False, True, False, False]


class _Unseekable(io.RawIOBase):
    """A write-only stream zipfile cannot seek in: it writes data descriptors after the members."""

    def __init__(self) -> None:
        self.data = bytearray()

    def writable(self) -> bool:
        return True

    def write(self, b) -> int:
        self.data += b
        return len(b)


def test_members_with_data_descriptors(tmp_path: Path) -> None:
    sink = _Unseekable()
    with zipfile.ZipFile(sink, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("a.xml", b"<a>" * 500)
        with z.open("b.xml", "w") as f:
            f.write(b"<b>" * 700)
    src = tmp_path / "dd.zip"
    src.write_bytes(bytes(sink.data))
    with zipfile.ZipFile(src) as z:
        assert z.getinfo("b.xml").flag_bits & 0x08
        out = tmp_path / "out.zip"
        with open(out, "wb") as f:
            w = zipcopy.ZipCopier(f)
            for info in z.infolist():
                w.copy(z, info)
            w.add("c.xml", b"<c/>")
            w.close()
    with zipfile.ZipFile(out) as z:
        assert z.testzip() is None
        assert z.read("a.xml") == b"<a>" * 500 and z.read("b.xml") == b"<b>" * 700 and z.read("c.xml") == b"<c/>"
