"""CSV and XML result files made in two halves side by side (kcengine.native.two_halves) are byte
for byte the files one pass writes, read back exact, and a failure of either half leaves no file."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import FMU_PATH, require_built

from kcengine import VirtualKCTestRig
from kcengine.native import two_halves
from kcengine.plan.standard import bounce_schedule
from kcengine.results import files


@pytest.fixture(scope="module")
def result():
    """A real bounce run with special values put in around the middle row (where the halves meet): the
    row above repeated (the second half's first row is formatted whole), NaN, -0, a subnormal."""
    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py")) as rig:
        r = rig.run(bounce_schedule(period_s=10.0, cycles=1, sample_rate=200.0))
    data = np.array(r.data)
    assert data.size >= two_halves.MIN_VALUES, "the table must be large enough to be split"
    h = len(r.time) // 2
    data[h] = data[h - 1]
    data[h, 0], data[h + 1, 1], data[h - 1, 2], data[h, 3] = np.nan, -0.0, 5e-324, -np.inf
    return type(r)(r.time, data, *r.__reduce__()[1][2:])


@pytest.fixture
def cpus():
    yield two_halves.set_text_cpus
    two_halves.set_text_cpus(None)


@pytest.mark.parametrize("fmt", ["csv", "xml"])
def test_two_halves_write_the_one_pass_bytes(result, cpus, tmp_path, fmt):
    cpus(1)
    assert not two_halves.halves_wanted(result.data.size)
    one = files.save(result, tmp_path / f"one.{fmt}").read_bytes()
    cpus(2)
    assert two_halves.halves_wanted(result.data.size)
    two = files.save(result, tmp_path / f"two.{fmt}")
    assert two.read_bytes() == one
    back = files.load(two)
    assert np.array_equal(back.data.view(np.uint64), np.asarray(result.data).view(np.uint64))
    assert np.array_equal(back.time.view(np.uint64), result.time.view(np.uint64))


def test_a_failed_half_raises_and_leaves_no_file(result, cpus, tmp_path, monkeypatch):
    """The second half's error reaches the caller, and the temporary file is removed (no half file)."""
    from kcengine import native

    cpus(2)
    real = native.format_rows
    calls = []

    def failing(lib, first, table, *args, **kwargs):
        calls.append(len(table))
        if len(calls) == 2:  # the second half
            raise OSError(28, "No space left on device")
        yield from real(lib, first, table, *args, **kwargs)

    monkeypatch.setattr(native, "format_rows", failing)
    with pytest.raises(OSError, match="No space left"):
        files.save(result, tmp_path / "r.csv")
    assert len(calls) == 2 and sorted(p.name for p in tmp_path.iterdir()) == []
