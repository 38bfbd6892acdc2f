"""columntext.c's kc_write_columns (kcengine.native.write_columns), the XML result file's samples in one
C call: the same bytes as the document's pieces joined with numtext.c's column text
(native.format_column, the way the XML writer streamed them before), for contiguous and strided
columns, short and empty ones, pieces longer than the buffer and the smallest buffer; the XML file
byte for byte as that writer made it (a real run, special values); a failing write raises OSError
with its errno, and a write stopped by the file size limit halfway keeps the old file."""

from __future__ import annotations

import errno
import io
import math
import os
import resource
import signal

import numpy as np
import pytest
from conftest import FMU_PATH, require_built

from kcengine import KCResult, VirtualKCTestRig, native
from kcengine.plan.standard import bounce_schedule
from kcengine.results.formats import xml as xml_format
from kcengine.results.formats.xml import VALUES_PER_LINE, read_xml, write_xml


@pytest.fixture(scope="module")
def lib():
    library = native.load()
    if library is None:
        pytest.fail(f"the C library is unavailable: {native.unavailable_reason()}")
    return library


@pytest.fixture(scope="module")
def real() -> KCResult:
    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py")) as rig:
        result = rig.run(bounce_schedule(period_s=2.0), record_inputs=True)
    data = np.array(result.data)
    for j, value in enumerate([math.nan, math.inf, -math.inf, -0.0, 5e-324, 1e-310]):
        data[j * 5 : j * 5 + 3, 2 + j] = value
    return KCResult(result.time, data, result.channels, setup_offsets=result.setup_offsets, phases=result.phases,
                    vehicle_name=result.vehicle_name, metadata=result.metadata, log=result.log,
                    inputs=result.inputs)


def _streamed(lib, pieces, columns, per_line: int, separator: str = " ", line_end: str = "\n") -> bytes:
    """Today's reference: each piece, then its column by native.format_column (a chunk at a time)."""
    out = [pieces[0]]
    for values, piece in zip(columns, pieces[1:], strict=True):
        out.extend(bytes(chunk) for chunk in native.format_column(lib, values, per_line, separator, line_end))
        out.append(piece)
    return b"".join(out)


def _written(lib, tmp_path, pieces, columns, per_line: int, **kw) -> bytes:
    path = tmp_path / "columns.txt"
    with path.open("wb") as f:
        native.write_columns(lib, f.fileno(), pieces, columns, per_line, **kw)
    return path.read_bytes()


@pytest.mark.parametrize("buffer", [None, 0, 1000], ids=["default", "smallest", "1000 bytes"])
def test_the_text_is_the_pieces_and_format_column(buffer, lib, tmp_path, monkeypatch):
    if buffer is not None:
        monkeypatch.setattr(native, "_COLUMNS_BUFFER_BYTES", buffer)  # below the least: the least
    rng = np.random.default_rng(7)
    table = rng.standard_normal((4099, 6)) * 10.0 ** rng.integers(-9, 9, (4099, 6))
    table[::3, 2] = 1.5  # copies of the value before
    table[:, 4] = -0.0
    table[10:20, 5] = [math.nan, math.inf, -math.inf, 5e-324, -0.0, 0.0, 1e16, 1e-5, 123456789.0, -1e300]
    columns = [np.arange(4099) / 7.0, *table.T, table[:3, 1], np.empty(0), table[::2, 3], rng.random(7)]
    assert not columns[1].flags.c_contiguous  # a table's column, read in place
    pieces = [f"<piece {i}>".encode() * (i * 997 % 5000) for i in range(len(columns) + 1)]
    pieces[3] = b"x" * 300_000  # longer than the default buffer
    for per_line in (10, 1, 3, 5000):  # 5000: more than the C part of a strided column
        assert _written(lib, tmp_path, pieces, columns, per_line) == _streamed(lib, pieces, columns, per_line)
    assert _written(lib, tmp_path, pieces, columns, 4, separator=",", line_end=";") == _streamed(
        lib, pieces, columns, 4, ",", ";")
    assert _written(lib, tmp_path, [b"only"], [], 10) == b"only"


def test_bad_arguments_are_refused(lib, tmp_path):
    with pytest.raises(ValueError, match="pieces"):
        _written(lib, tmp_path, [b"a"], [np.zeros(3)], 10)
    with pytest.raises(ValueError, match="1-D"):
        _written(lib, tmp_path, [b"a", b"b"], [np.zeros((3, 2))], 10)
    with pytest.raises(ValueError, match="ASCII"):
        _written(lib, tmp_path, [b"a", b"b"], [np.zeros(3)], 10, separator="  ")


def test_a_failing_write_raises_its_errno(lib, tmp_path):
    with open("/dev/full", "wb") as f, pytest.raises(OSError) as info:
        native.write_columns(lib, f.fileno(), [b"a", b"b"], [np.zeros(100_000)], 10)
    assert info.value.errno == errno.ENOSPC
    path = tmp_path / "read-only"
    path.write_bytes(b"")
    fd = os.open(path, os.O_RDONLY)
    try:
        with pytest.raises(OSError) as info:
            native.write_columns(lib, fd, [b"a", b"b"], [np.zeros(3)], 10)
        assert info.value.errno == errno.EBADF
    finally:
        os.close(fd)


def _xml_as_streamed(lib, result: KCResult, path) -> bytes:
    """The XML file as write_xml made it before the one C call (its tree, format_column per column)."""
    columns: list[np.ndarray] = []
    tree = xml_format._tree(result, path, columns)
    text = io.BytesIO()
    tree.write(text, encoding="utf-8", xml_declaration=True)
    pieces = text.getvalue().split(xml_format._PLACE.encode())
    return _streamed(lib, pieces, columns, VALUES_PER_LINE) + b"\n"


@pytest.mark.parametrize("buffer", [None, 0], ids=["default", "smallest"])
def test_the_xml_file_is_byte_for_byte_as_before(buffer, lib, real, tmp_path, monkeypatch):
    if buffer is not None:
        monkeypatch.setattr(native, "_COLUMNS_BUFFER_BYTES", buffer)
    assert real.inputs and len(real) % VALUES_PER_LINE  # inputs' columns; a short last line
    path = write_xml(real, tmp_path / "r.xml")
    assert path.read_bytes() == _xml_as_streamed(lib, real, path)
    back = read_xml(path)
    np.testing.assert_array_equal(back.data.view(np.uint64), real.data.view(np.uint64))


def test_a_write_stopped_by_the_file_size_limit_keeps_the_old_file(lib, real, tmp_path):
    """A real failure inside the C call (EFBIG halfway through the samples): OSError, the old file as
    it was, no temporary file left."""
    path = write_xml(real, tmp_path / "r.xml")
    old = path.read_bytes()
    other = KCResult(real.time, real.data * 2.0, real.channels, vehicle_name="another car")
    soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
    handler = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # the write fails with EFBIG instead
    try:
        resource.setrlimit(resource.RLIMIT_FSIZE, (len(old) // 2, hard))
        with pytest.raises(OSError) as info:
            write_xml(other, path)
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))
        signal.signal(signal.SIGXFSZ, handler)
    assert info.value.errno == errno.EFBIG
    assert path.read_bytes() == old
    assert [p.name for p in tmp_path.iterdir()] == [path.name]
