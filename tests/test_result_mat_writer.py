"""kcrig's own MAT-file writer (kcengine/results/formats/mat_elements.py) against scipy.io.savemat,
the writer it replaces: the same bytes after the header's creation time for the same variables,
and scipy.io.loadmat reads both files to the same variables (names, classes, shapes, values bit
for bit); a run on the real FMU, odd text and special values, a result without samples; refused
values name the field and leave no file; a write failing or interrupted halfway keeps the old file."""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.io
from conftest import FMU_PATH, require_built

from kcengine import KCResult, VirtualKCTestRig
from kcengine.plan.standard import bounce_schedule
from kcengine.results.files import ResultFileError
from kcengine.results.formats import mat as mat_format
from kcengine.results.formats.mat import read_mat, write_mat

_HEADER_TEXT = 116  # the MAT-file header's description, which holds the creation time


def _odd() -> KCResult:
    """Special doubles, text beyond ASCII (two- to four-byte UTF-8), empty and NUL-ended strings,
    a NaN set-up offset, recorded inputs, a one-sample phase table."""
    n = 11
    t = np.arange(n) / 7.0
    special = np.array([-0.0, math.nan, math.inf, -math.inf, 5e-324, 1.7976931348623157e308, math.pi])
    toe = np.zeros(n)
    toe[: special.size] = special
    base = KCResult.from_channels(
        t,
        {"FL toe": toe, 10: 3000.0 + t, "RR.camber": -t},
        phases={"bounce": (0.0, 1.0)},
        setup_offsets={"FL Fz": 1000.0 / 3.0, "FL toe": math.nan},
        vehicle_name="Citroën ✓ 𝄞 <&>",
        metadata={"test_no": "3.3.1", "sample_rate": 7.0, "note": "a\nb", "empty": ""},
    )
    return KCResult(base.time, base.data, base.channels, setup_offsets=base.setup_offsets, phases=base.phases,
                    vehicle_name=base.vehicle_name, metadata=base.metadata,
                    log=["[OK] one", "", "é", "a NUL\0 in\0", "\0", "four"],
                    inputs={"table_z": 0.01 * t, "coord_system_set": (t > 0.5).astype(float)})


@pytest.fixture(scope="module")
def real() -> KCResult:
    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py")) as rig:
        return rig.run(bounce_schedule(period_s=2.0), record_inputs=True)


def _results(real: KCResult) -> dict[str, KCResult]:
    return {
        "real": real,
        "odd": _odd(),
        "no samples": KCResult.from_channels([], {"FL toe": [], "FL Fz": []}, setup_offsets={"FL Fz": 1.5}),
        "no channels": KCResult.from_channels([0.0, 0.5], {}),
    }


def _savemat(result: KCResult, path: Path) -> bytes:
    """The file scipy.io.savemat writes for the same variables, as write_mat wrote it before."""
    out = io.BytesIO()
    scipy.io.savemat(out, mat_format._variables(result, path), do_compression=False, oned_as="column",
                     long_field_names=True)
    return out.getvalue()


def _same(ours, theirs, where: str) -> None:
    """loadmat's values equal: type, dtype, shape; structs field by field, cells item by item, numbers
    bit for bit."""
    assert type(ours) is type(theirs), where
    if not isinstance(theirs, np.ndarray):
        assert ours == theirs, where
        return
    assert (ours.dtype, ours.shape) == (theirs.dtype, theirs.shape), where
    if theirs.dtype.names:
        for item_ours, item_theirs in zip(ours.ravel(), theirs.ravel(), strict=True):
            for name in theirs.dtype.names:
                _same(item_ours[name], item_theirs[name], f"{where}.{name}")
    elif theirs.dtype == object:
        for i, (a, b) in enumerate(zip(ours.ravel(), theirs.ravel(), strict=True)):
            _same(a, b, f"{where}{{{i + 1}}}")
    elif theirs.dtype.kind == "f":
        np.testing.assert_array_equal(ours.view(np.uint64), theirs.view(np.uint64), err_msg=where)
    else:
        np.testing.assert_array_equal(ours, theirs, err_msg=where)


@pytest.mark.parametrize("case", ["real", "odd", "no samples", "no channels"])
def test_the_bytes_are_savemats(case, real, tmp_path):
    result = _results(real)[case]
    path = write_mat(result, tmp_path / "r.mat")
    ours, theirs = path.read_bytes(), _savemat(result, path)
    assert ours[_HEADER_TEXT:] == theirs[_HEADER_TEXT:]
    assert ours[:_HEADER_TEXT].startswith(b"MATLAB 5.0 MAT-file Platform: ")
    assert ours[:_HEADER_TEXT].rstrip(b"\0").decode("ascii").split("Created on: ")[1]  # a time


@pytest.mark.parametrize("case", ["real", "odd", "no samples", "no channels"])
def test_loadmat_reads_the_same_variables(case, real, tmp_path):
    result = _results(real)[case]
    ours = write_mat(result, tmp_path / "ours.mat")
    theirs = tmp_path / "theirs.mat"
    theirs.write_bytes(_savemat(result, ours))
    assert scipy.io.whosmat(ours) == scipy.io.whosmat(theirs)  # names, shapes, MATLAB classes
    for options in ({}, {"squeeze_me": False, "chars_as_strings": True, "mat_dtype": False},
                    {"simplify_cells": True}):
        a, b = scipy.io.loadmat(ours, **options), scipy.io.loadmat(theirs, **options)
        names = [k for k in b if not k.startswith("__")]
        assert [k for k in a if not k.startswith("__")] == names
        for name in names:
            if options.get("simplify_cells"):
                assert repr(a[name]) == repr(b[name]), name  # dicts, lists, str: NaN-safe through repr
            else:
                _same(a[name], b[name], name)
    back = read_mat(ours)
    assert back.vehicle_name == result.vehicle_name
    assert list(back.log) == [line.replace("\0", " ") if line.rstrip("\0") else "" for line in result.log]  # as savemat
    np.testing.assert_array_equal(back.data.view(np.uint64), np.asarray(result.data).view(np.uint64))


def test_a_channel_of_a_table_and_its_copy_make_the_same_file(tmp_path):
    """A channel is a strided column of the result's table; a contiguous copy gives the same bytes."""
    result = _odd()
    copy = KCResult(result.time.copy(), np.asfortranarray(result.data), result.channels,
                    setup_offsets=result.setup_offsets, phases=result.phases, vehicle_name=result.vehicle_name,
                    metadata=result.metadata, log=result.log, inputs=result.inputs)
    a = write_mat(result, tmp_path / "a.mat").read_bytes()
    b = write_mat(copy, tmp_path / "b.mat").read_bytes()
    assert a[_HEADER_TEXT:] == b[_HEADER_TEXT:]


def test_text_utf8_cannot_carry_is_refused_naming_the_field(tmp_path):
    path = tmp_path / "r.mat"
    path.write_bytes(b"previous result")
    bad = KCResult.from_channels([0.0], {"FL toe": [0.0]}, vehicle_name="car \udc80")
    with pytest.raises(ResultFileError, match=r"kcrig_header\.vehicle") as info:
        write_mat(bad, path)
    assert str(path) in str(info.value) and "UTF-8" in str(info.value)
    assert path.read_bytes() == b"previous result"
    assert [p.name for p in tmp_path.iterdir()] == [path.name]


class _Full:
    """A file that takes ``room`` bytes, then fails as a full disk (or is interrupted) mid-write."""

    def __init__(self, f, room: int, error: BaseException) -> None:
        self.f, self.room, self.error = f, room, error

    def write(self, data) -> int:
        data = memoryview(data).cast("B")
        if data.nbytes > self.room:
            self.f.write(data[: self.room])
            self.room = 0
            raise self.error
        self.room -= data.nbytes
        return self.f.write(data)


@pytest.mark.parametrize("error", [OSError("disk full (simulated)"), KeyboardInterrupt()],
                         ids=["failed", "interrupted"])
def test_a_write_stopped_halfway_keeps_the_old_file(error, real, tmp_path, monkeypatch):
    path = write_mat(real, tmp_path / "r.mat")
    old = path.read_bytes()
    other = KCResult(real.time, real.data * 2.0, real.channels, vehicle_name="another car")
    write = mat_format.write_variables
    seen = []

    def stopped(f, variables):
        seen.append(True)
        write(_Full(f, len(old) // 2, error), variables)

    with monkeypatch.context() as patch:
        patch.setattr(mat_format, "write_variables", stopped)
        with pytest.raises(type(error)):
            write_mat(other, path)
    assert seen and path.read_bytes() == old
    assert [p.name for p in tmp_path.iterdir()] == [path.name]
    write_mat(other, path)
    assert read_mat(path).vehicle_name == "another car"
