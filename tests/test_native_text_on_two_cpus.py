"""CSV and XML result files made on two CPUs (kcengine.native.text_on_two_cpus) are byte for byte the
one-pass files, read back exact, whatever the segment size; an error of the helper reaches the caller and
leaves no file."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import FMU_PATH, require_built

from kcengine import VirtualKCTestRig
from kcengine.native import text_on_two_cpus
from kcengine.plan.standard import bounce_schedule
from kcengine.results import files


@pytest.fixture(scope="module")
def result():
    """A real bounce run with special values where segments meet (the row above repeated, NaN, -0, a
    subnormal, -inf)."""
    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py")) as rig:
        r = rig.run(bounce_schedule(period_s=10.0, cycles=1, sample_rate=200.0))
    data = np.array(r.data)
    assert data.size >= text_on_two_cpus.MIN_VALUES
    for h in (len(r.time) // 2, len(r.time) // 3):
        data[h] = data[h - 1]
        data[h, 0], data[h + 1, 1], data[h - 1, 2], data[h, 3] = np.nan, -0.0, 5e-324, -np.inf
    return type(r)(r.time, data, *r.__reduce__()[1][2:])


@pytest.fixture
def cpus():
    yield text_on_two_cpus.set_text_cpus
    text_on_two_cpus.set_text_cpus(None)


@pytest.mark.parametrize("fmt", ["csv", "xml"])
@pytest.mark.parametrize("segment_bytes", [text_on_two_cpus.SEGMENT_BYTES, 300_000, 3_000, 1])
def test_text_on_two_cpus_is_the_one_pass_bytes(result, cpus, tmp_path, monkeypatch, segment_bytes, fmt):
    cpus(1)
    assert not text_on_two_cpus.wanted(result.data.size)
    one = files.save(result, tmp_path / f"one.{fmt}").read_bytes()
    cpus(2)
    monkeypatch.setattr(text_on_two_cpus, "SEGMENT_BYTES", segment_bytes)  # pairs, odd counts, one row/column each
    assert text_on_two_cpus.wanted(result.data.size)
    two = files.save(result, tmp_path / f"two.{fmt}")
    assert two.read_bytes() == one
    back = files.load(two)
    assert np.array_equal(back.data.view(np.uint64), np.asarray(result.data).view(np.uint64))
    assert np.array_equal(back.time.view(np.uint64), result.time.view(np.uint64))


def test_an_error_of_the_helper_reaches_the_caller_and_leaves_no_file(result, cpus, tmp_path, monkeypatch):
    from kcengine import native

    cpus(2)
    monkeypatch.setattr(text_on_two_cpus, "SEGMENT_BYTES", 200_000)
    real = native.format_rows
    calls = []

    def failing(lib, first, table, *args, **kwargs):
        calls.append(len(table))
        if len(calls) == 2:  # the first pair's second segment: the helper's
            raise OSError(28, "No space left on device")
        yield from real(lib, first, table, *args, **kwargs)

    monkeypatch.setattr(native, "format_rows", failing)
    with pytest.raises(OSError, match="No space left"):
        files.save(result, tmp_path / "r.csv")
    assert len(calls) == 2 and list(tmp_path.iterdir()) == []
