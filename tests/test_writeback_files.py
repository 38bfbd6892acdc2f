"""The write-back's result files (written in a thread while the flow goes on), its loop pictures
(drawn on a kept figure, or in a process of their own): on copies of the example workbook and the
real FMU, the book read back with openpyxl, the files with pandas, the pictures decoded with Pillow.
"""

from __future__ import annotations

import contextlib
import io
import os
import signal
import zipfile
from concurrent.futures.process import BrokenProcessPool

import numpy as np
import pandas as pd
import pytest
from openpyxl import load_workbook
from PIL import Image

from kcengine.analysis.plot_set import loop_plots
from kcengine.results import files
from kcengine.run.processes import default_jobs
from kcengine.run.rig import VirtualKCTestRig, run_test
from kcengine.spec import TESTS_SHEET, default_workbook
from kcengine.spec.workbook import read_tests
from kcengine.writeback import charts
from kcengine.writeback.flow import run_workbook
from kcengine.writeback.pictures import PictureProcess
from tests.conftest import FMU_PATH, default_sigint, require_built
from tests.test_writeback_workbook import _copy


def test_a_result_file_that_cannot_be_written_fails_its_row_only(tmp_path):
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    path = _copy(tmp_path)
    results = tmp_path / "book results"
    blocker = results / "test_6.1.csv"  # a folder where the file goes: the atomic replace cannot put it there
    blocker.mkdir(parents=True)
    (blocker / "keep.txt").write_text("the user's")
    report = run_workbook(path, tests=["0", "6.1", "7.1"], jobs=1)

    assert [(t.test_no, t.status) for t in report.tests] == [("0", "ok"), ("6.1", "failed"), ("7.1", "ok")]
    assert "test_6.1.csv" in report.tests[1].message
    assert (blocker / "keep.txt").read_text() == "the user's"
    assert sorted(p.name for p in results.iterdir()) == ["test_0.csv", "test_6.1.csv", "test_7.1.csv"]  # no temp files

    wb = load_workbook(path, read_only=False)
    assert "T0" in wb.sheetnames and "T7.1" in wb.sheetnames and "T6.1" not in wb.sheetnames
    tests = [list(r) for r in wb[TESTS_SHEET].iter_rows(values_only=True)]
    header = tests[0]
    by_no = {r[0]: r for r in tests[1:] if r and r[0] is not None}
    assert by_no["6.1"][header.index("Status")] == "failed"
    assert "test_6.1.csv" in by_no["6.1"][header.index("Message")]
    assert by_no["7.1"][header.index("Status")] == "ok"

    # each file that was written holds what its channel sheet holds, to the last bit; the channel
    # cells shown to 4 decimals, the time to 3
    for number in ("0", "7.1"):
        frame = pd.read_csv(results / f"test_{number}.csv", comment="#", header=[0, 1])
        ws = wb[f"T{number}"]
        assert [c.value for c in ws[3]][: frame.shape[1]] == [name for name, _ in frame.columns]
        sheet = np.array([[np.nan if v is None else v for v in row]
                          for row in ws.iter_rows(min_row=6, max_col=frame.shape[1], values_only=True)], dtype=float)
        np.testing.assert_array_equal(sheet, frame.to_numpy(dtype=float))
        assert ws.cell(row=6, column=2).number_format == "0.0000"
        assert ws.cell(row=6 + len(frame) - 1, column=frame.shape[1]).number_format == "0.0000"
        assert ws.cell(row=7, column=1).number_format == "0.000"


@pytest.fixture(scope="module")
def loop_runs():
    """Tests 1.1, 4.1 and 1.2 run on the real FMU: two two-panel pictures and a one-panel one."""
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    tests = read_tests(default_workbook())
    with VirtualKCTestRig(FMU_PATH) as rig:
        return [(tests[n], run_test(rig, tests[n])) for n in ("1.1", "4.1", "1.2")]


def test_a_loop_picture_on_the_kept_figure_is_that_of_a_fresh_one(loop_runs):
    fresh = []
    for test, result in loop_runs:
        charts._FIGURES.clear()
        fresh.append(charts.picture_of(result, test, 40, 1))
    kept = [charts.picture_of(result, test, 40, 1) for test, result in loop_runs]  # 1.2 after 1.1 and 4.1
    assert [p.png for p in kept] == [p.png for p in fresh]
    assert len({p.png for p in kept}) == 3

    for picture, (test, _) in zip(kept, loop_runs, strict=True):
        image = Image.open(io.BytesIO(picture.png))
        assert image.format == "PNG" and image.size == (picture.width_px, picture.height_px) == (1000, 420)
        pixels = np.asarray(image.convert("RGB")).reshape(-1, 3)
        colours = {tuple(c) for c in pixels[:: 7]}
        assert len(colours) > 50  # lines, text and anti-aliasing, not a blank canvas
        assert picture.description.startswith(f"Test {test.test_no} ")


def test_the_kept_figure_scales_to_each_tests_data(loop_runs):
    """A test drawn after another with a larger range gets its own axis limits (the loops fill the panel)."""
    (lateral, result_a), _, (anti, result_b) = loop_runs
    panels = loop_plots(anti)[1]
    charts.picture_of(result_a, lateral, 1, 1)
    charts.picture_of(result_b, anti, 1, 1)
    figure = charts._FIGURES[len(panels)]
    for ax, panel in zip(figure.axes, panels, strict=True):
        xs = np.concatenate([result_b.get_channel(line.x) for line in panel.lines])
        lo, hi = ax.get_xlim()
        span = xs.max() - xs.min()
        assert lo <= xs.min() and hi >= xs.max() and (hi - lo) < 1.2 * span


def test_the_picture_process_draws_what_this_process_draws_and_a_broken_one_is_replaced(loop_runs):
    pictures = [charts.loop_picture(result, test) for test, result in loop_runs]
    charts._FIGURES.clear()
    here = [charts.draw_loops(p) for p in pictures]
    with PictureProcess() as process:
        drawn = [process.submit(p) for p in pictures]
        assert [PictureProcess.png(p, d) for p, d in zip(pictures, drawn, strict=True)] == here
        for child in list(process._pool._processes.values()):  # the process dies (killed, out of memory)
            os.kill(child.pid, signal.SIGKILL)
            child.join()
        again = process.submit(pictures[0])
        assert PictureProcess.png(pictures[0], again) == here[0]  # drawn here instead
        with pytest.raises(BrokenProcessPool):
            again.result()


_INTERRUPTED_START = """
import multiprocessing, os, signal, sys
from concurrent.futures import ProcessPoolExecutor
import numpy as np
from kcengine.writeback.charts import LoopPicture
from kcengine.writeback.pictures import PictureProcess
spawn = ProcessPoolExecutor._adjust_process_count
def interrupted(self):
    spawn(self)  # the picture process has started; the executor's manager thread not yet
    os.kill(os.getpid(), signal.{signal})
ProcessPoolExecutor._adjust_process_count = interrupted
signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # as kcrig's own: raised where the main thread is
picture = LoopPicture("1.1", "lateral", (("Fy", "toe", (("FL", np.arange(3.0), np.arange(3.0)),)),))
try:
    with PictureProcess() as process:
        process.submit(picture)
        print("not stopped")
except (KeyboardInterrupt, SystemExit) as exc:
    print("stopped", type(exc).__name__, len(multiprocessing.active_children()))
"""


@pytest.mark.parametrize("signum", ["SIGINT", "SIGTERM"])
def test_a_signal_while_the_picture_process_starts_stops_the_run_and_leaves_no_process(signum):
    """Ctrl-C (or SIGTERM) just after the executor started its process, before its manager thread: the
    signal still stops the caller, and leaving the PictureProcess stops the process. Without that, the
    process waits for work for ever, holding the caller's output open (seen: `kcrig` ended, its pipe
    did not)."""
    import subprocess
    import sys
    from pathlib import Path

    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    proc = subprocess.Popen([sys.executable, "-c", _INTERRUPTED_START.replace("{signal}", signum)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=default_sigint)
    try:
        out, err = proc.communicate(timeout=60)  # an orphaned process keeps the pipes open: a timeout
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)  # the whole group: an orphaned process too
        proc.wait()
    name = "KeyboardInterrupt" if signum == "SIGINT" else "SystemExit"
    assert out.split() == ["stopped", name, "0"], err
    assert "Traceback" not in err, err


def test_a_run_with_the_picture_process_writes_every_loops_picture(tmp_path, monkeypatch):
    """Four loops tests in a serial run (the flow then draws in the picture process, a CPU being
    free): the book's PNGs, decoded from the written file, are those drawn here from the result
    files read back."""
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    sent = []
    submit = PictureProcess.submit
    monkeypatch.setattr(PictureProcess, "submit", lambda self, p: sent.append(p.test_no) or submit(self, p))
    numbers = ["1.1", "1.3", "2.1", "4.1"]
    assert sum(charts.draws_loops(t) for n, t in read_tests(default_workbook()).items() if n in numbers) >= 4
    path = _copy(tmp_path)
    report = run_workbook(path, into=tmp_path / "out.xlsx", tests=numbers, jobs=1)
    assert [t.status for t in report.tests] == ["ok"] * 4
    assert sent == (numbers if default_jobs() > 1 else [])
    with zipfile.ZipFile(tmp_path / "out.xlsx") as package:
        names = sorted((n for n in package.namelist() if n.startswith("xl/media/")),
                       key=lambda n: int("".join(ch for ch in n if ch.isdigit()) or 0))
        media = [package.read(n) for n in names]  # in the order the sheets were added: the rows'
    tests = read_tests(path)
    expected = []
    for t in report.tests:
        result = files.load(t.result_file)
        expected.append(charts.draw_loops(charts.loop_picture(result, tests[t.test_no])))
    assert len(media) == len(expected) == 4
    for got, want in zip(media, expected, strict=True):
        if got == want:
            continue
        # Same picture, pixel for pixel but for the odd antialiased edge: seen once in a full CI run
        # (bytes differed between the picture process and this one; not reproduced in isolation).
        a = np.asarray(Image.open(io.BytesIO(got)).convert("RGB"), dtype=int)
        b = np.asarray(Image.open(io.BytesIO(want)).convert("RGB"), dtype=int)
        assert a.shape == b.shape
        assert np.mean(np.any(a != b, axis=2)) < 0.002, "a different picture, not an antialiasing edge"
    assert all(Image.open(io.BytesIO(png)).size == (1000, 420) for png in media)
