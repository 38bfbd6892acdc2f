"""Command line: ``kcrig demo`` and ``kcrig channels`` (also ``python -m kcengine``).

``kcrig demo [--out DIR] [--kinematic]`` runs the set-up, a bounce test and a roll test on the
example vehicle with the real FMU, prints a short K&C summary (bump steer, bump camber, wheel rate and
ride rate per corner, roll stiffness per axle) and writes the results as CSV into DIR (default
``out/``): ``setup.csv``, ``bounce.csv``, ``roll.csv`` and ``metrics.csv``. ``--kinematic`` runs the
car with every bushing, the top mount and the tie rods as ideal joints (the FMU's ``kinematic``
parameter), to tell kinematics from compliance.

``kcrig channels`` prints the channel table.

``kcrig compliance [--axle F|R] [--at "wheel centre"|"contact patch"] [--out FILE]`` prints an axle's
compliance matrix at set-up (:mod:`kcengine.analysis.compliance`) and its in-phase / anti-phase combinations.

``kcrig compare MEASUREMENT RESULT [--map MAP] [--tolerances FILE] [--out FILE]`` compares a measurement
with the simulated result of the same test (:func:`kcengine.correlation.compare.compare`, docs/correlation-compare.md):
exit status 0 when every metric is within its tolerance band, 3 when one is out of band.

``kcrig run BOOK.xlsx --write-back [--into OTHER.xlsx]`` writes the results into the workbook (or a
copy): :func:`kcengine.writeback.flow.run_workbook`, docs/excel-guide.md.

``kcrig run WORKBOOK [--tests ...]`` runs the tests named (default: all, in row order; the
workbook is read once), writes each test's result file while the next test simulates, and shows a progress line on stderr while it runs (the test, ``[k/n]``,
and the simulated time within it), when stderr is a terminal; ``--quiet`` turns it off, ``--progress``
forces it on (e.g. into a log file). stdout gets one line per finished test either way. ``--jobs N``
runs the tests in N worker processes (:mod:`kcengine.run.pool`): a line per test as it finishes, a
failed test one error line while the others go on (exit status 1). The default ``--jobs auto`` is the
CPUs this process may use, no more than the tests named; one job (``--jobs 1``, one CPU, one test)
runs in this process, in the order given.

Errors of kcengine (:class:`~kcengine.errors.KcrigError`) and of the operating system on the files
named (:class:`OSError`) are printed as one line and give exit status 1; an ``--out`` that cannot be
written is found before anything is simulated. Ctrl-C gives exit status 130 and SIGTERM 143, each
with one line: both unwind the program like an exception, so the rig is freed, its extracted FMU
deleted, and a result file being written is left out (its temporary file removed,
:func:`kcengine.results.formats.common.atomic_path`); files of finished tests stay (``kcrig run``
finishes the file of the test before the one interrupted, which was being written meanwhile).
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import math
import os
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from . import interrupts
from .errors import KcrigError
from .interrupts import Terminated
from .paths import writable_folder
from .progress import ProgressLine, wants_progress

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["Terminated", "main", "run_demo", "summary_table", "writable_file", "writable_folder"]

# ``kcrig --help`` must start in a fraction of a second: pandas, FMPy, numpy, the result formats and
# the analysis are imported by the commands that use them. The rig and the result files are module
# attributes on first use (PEP 562), so that a test can replace them (``monkeypatch.setattr(cli,
# "VirtualKCTestRig", ...)``); the commands look them up through :func:`_lazy`.
_LAZY_ATTRIBUTES = {"VirtualKCTestRig": (".run.rig", "VirtualKCTestRig"), "resultfiles": (".results.files", None)}


def __getattr__(name: str) -> Any:
    if name not in _LAZY_ATTRIBUTES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from importlib import import_module

    module, attribute = _LAZY_ATTRIBUTES[name]
    value = import_module(module, __package__)
    value = value if attribute is None else getattr(value, attribute)
    globals()[name] = value
    return value


def _lazy(name: str) -> Any:
    """A lazy module attribute (or what replaced it)."""
    return globals()[name] if name in globals() else __getattr__(name)


def summary_table(metrics: pd.DataFrame) -> pd.DataFrame:
    """Metrics pivoted for printing: one row per metric (with unit), one column per corner or axle."""
    frame = metrics.assign(metric=metrics["metric"] + " [" + metrics["unit"] + "]")
    table = frame.pivot_table(index="metric", columns="location", values="value", sort=False, dropna=False)
    order = [c for c in ("FL", "FR", "RL", "RR", "F", "R", "total") if c in table.columns]
    return table[order]


def run_demo(
    out: Path,
    fmu_path: Path | None = None,
    vehicle: Path | None = None,
    sample_rate: float = 100.0,
    period_s: float = 45.0,
    echo: Callable[[str], object] = print,
    kinematic: bool = False,
) -> pd.DataFrame:
    """Run set-up, bounce and roll; write CSVs into ``out``; return the metrics DataFrame.
    ``kinematic``: every bushing, the top mount and the tie rods ideal joints. Each line tells the
    simulation and the writing of its file apart."""
    import pandas as pd

    from .analysis.metrics import bounce_metrics, roll_metrics
    from .plan.standard import bounce_schedule, roll_schedule, setup_schedule

    writable_folder(out)
    resultfiles = _lazy("resultfiles")
    parameters = {"kinematic": True} if kinematic else None
    with _lazy("VirtualKCTestRig")(fmu_path, vehicle=vehicle, parameters=parameters) as rig:
        echo(f"FMU {rig.fmu_path} (GUID {rig.guid}), vehicle: {rig.vehicle_name or '(unnamed)'}"
             + (" (kinematic: ideal joints)" if kinematic else ""))
        results = {}
        for name, schedule in (
            ("setup", setup_schedule(sample_rate)),
            ("bounce", bounce_schedule(period_s=period_s, sample_rate=sample_rate)),
            ("roll", roll_schedule(period_s=period_s, sample_rate=sample_rate)),
        ):
            started = time.perf_counter()
            results[name] = rig.run(schedule)
            simulated = time.perf_counter()
            path = resultfiles.save(results[name], out / f"{name}.csv")
            written = time.perf_counter()
            echo(f"  {name}: {schedule.n_samples} samples: simulated in {simulated - started:.2f} s, "
                 f"written in {written - simulated:.2f} s -> {path}")
    metrics = pd.concat([bounce_metrics(results["bounce"]), roll_metrics(results["roll"])], ignore_index=True)
    _write_table(metrics, out / "metrics.csv")
    echo(f"  metrics -> {out / 'metrics.csv'}")
    return metrics


def writable_file(path: Path, option: str = "--out") -> Path:
    """``path`` as a file kcrig can write (its folder made and checked by :func:`writable_folder`)."""
    if path.is_dir():
        raise KcrigError(f"{option} {path}: expected a file name, got a folder")
    writable_folder(path.parent if str(path.parent) else Path("."), option)
    return path


def _write_table(frame: pd.DataFrame, path: Path) -> None:
    """A table as CSV, written whole or not at all (an interrupt leaves no partial file)."""
    from .results.formats.common import atomic_path

    with atomic_path(path) as tmp:
        frame.to_csv(tmp, index=False)


def _format_value(value: float) -> str:
    return "" if not math.isfinite(value) else f"{value:.4g}"


def _cmd_demo(args: argparse.Namespace) -> int:
    metrics = run_demo(Path(args.out), args.fmu, args.vehicle, args.sample_rate, args.period,
                       kinematic=args.kinematic)
    print()
    print(f"K&C summary (definitions and sign conventions: {Path(args.out) / 'metrics.csv'})")
    print(summary_table(metrics).to_string(float_format=_format_value, na_rep=""))
    return 0


def _cmd_list(args: argparse.Namespace) -> int:
    from .spec import list_tests

    for number, name in list_tests(args.workbook).items():
        print(f"{number:>6}  {name}")
    return 0


def _run_progress(args: argparse.Namespace) -> ProgressLine:
    """The progress line of ``kcrig run`` on stderr (see :func:`kcengine.progress.wants_progress`),
    made known to the log handler so that a warning does not land in the middle of it."""
    line = ProgressLine(sys.stderr, enabled=wants_progress(sys.stderr, args.quiet, args.progress))
    for handler in logging.getLogger("kcengine").handlers:
        if isinstance(handler, _StderrHandler):
            handler.progress = line
    return line


class _BackgroundWriter:
    """Writes one result file at a time in a thread while the next test simulates (the C step loop
    and the C number text both release the GIL, so on two cores the writing costs no wall time).

    The file is saved under a hidden pending name in its folder and moved onto its own name in the
    main thread (:meth:`finish`, :meth:`close`). An interrupt (Ctrl-C, SIGTERM) while the main thread
    waits for the file removes it, as a serial run leaves out the file it was writing; one while the
    next test simulates keeps it (that test was finished), once it is complete.
    """

    def __init__(self, save: Callable[[Any, Path], object]) -> None:
        self._save = save
        self._job: dict[str, Any] = {}

    def submit(self, result: Any, path: Path, done: str) -> None:
        """Start writing ``result`` to ``path``; ``done`` is printed when it is in place."""
        import secrets

        pending = path.with_name(f".{path.stem}.{secrets.token_hex(4)}.pending{path.suffix}")
        job: dict[str, Any] = {"path": path, "pending": pending, "done": done, "error": None,
                               "finished": threading.Event()}

        def work() -> None:
            try:
                self._save(result, pending)
            except BaseException as exc:  # noqa: BLE001 -- handed to the main thread by finish()
                job["error"] = exc
            finally:
                job["finished"].set()

        job["thread"] = threading.Thread(target=work, name="kcrig-writer", daemon=True)
        self._job = job  # before start: an interrupt in between leaves a job that never started (see _wait)
        job["thread"].start()

    @staticmethod
    def _wait(job: dict[str, Any]) -> None:
        """Until the job's thread has ended, or never started (an interrupt between submit's two
        lines); an Event, not Thread.join: an interrupted join marks the thread stopped while it still
        runs, bpo-45274."""
        while not job["finished"].wait(0.1):
            if job["thread"].ident is None:
                return

    def _join(self) -> dict[str, Any]:
        """Wait for the job's end; an interrupt while waiting waits on (a second or third Ctrl-C too,
        so the pending file is always removed), then is raised."""
        job = self._job
        if job:
            try:
                self._wait(job)
            except BaseException:
                while True:
                    try:
                        self._wait(job)
                        break
                    except BaseException:  # noqa: BLE001 -- a repeated interrupt: the clean-up goes on
                        continue
                self._job = {}
                with contextlib.suppress(OSError):
                    job["pending"].unlink()
                raise
        self._job = {}
        return job

    def finish(self) -> str | None:
        """Wait for the file being written and move it onto its name; its ``done`` line, or None when
        nothing was being written. The writer's error is raised here (an OSError naming the file)."""
        job = self._join()
        if not job:
            return None
        error = job["error"]
        if error is not None:
            with contextlib.suppress(OSError):
                job["pending"].unlink()
            if isinstance(error, OSError):
                raise OSError(error.errno, error.strerror or str(error), str(job["path"])) from None
            raise error
        os.replace(job["pending"], job["path"])
        return str(job["done"])

    def close(self) -> str | None:
        """At the end of a run, also one that stops early: wait for a file still being written and
        move it onto its name (a finished test's file stays when the run stops during the next
        test); its ``done`` line, or None when there was none or its write failed (removed then)."""
        job = self._join()
        if not job:
            return None
        if job["error"] is not None or job["thread"].ident is None:  # failed, or never started
            with contextlib.suppress(OSError):
                job["pending"].unlink()
            return None
        os.replace(job["pending"], job["path"])
        return str(job["done"])


def _cmd_run(args: argparse.Namespace) -> int:
    if args.geometry and (args.write_back or args.into is not None):
        raise KcrigError("--geometry: the write-back records the default channels; run without --write-back")
    if args.write_back or args.into is not None:
        return _run_write_back(args)
    if args.report or args.summary:
        raise KcrigError(f"{'--report' if args.report else '--summary'}: works with --write-back (the workbook's "
                         "run); for result files use 'kcrig report RESULTS... -o report.pdf'")
    if _job_count(args) > 1 and not args.geometry:
        from .run.processes import start_server

        start_server()  # first: the workers' server imports on another CPU while this process does
        return _run_jobs(args)
    from .spec import create_tests

    tests = create_tests(args.tests, workbook=args.workbook)  # the workbook read once; all validated first
    out = writable_folder(Path(args.out))
    line = _run_progress(args)
    writer = _BackgroundWriter(_lazy("resultfiles").save)

    def report(done: str | None) -> None:
        if done is not None:
            line.finish()  # before stdout: on a terminal both share the screen
            print(done, flush=True)

    try:
        with _lazy("VirtualKCTestRig")(args.fmu, vehicle=args.vehicle, geometry=args.geometry) as rig:
            for k, test in enumerate(tests, 1):
                interrupts.check()
                label = f"[{k}/{len(tests)}] {test.test_no} {test.name}"
                line.start(label)
                result = rig.run(test, progress=line.update)
                line.finish()  # this test's progress line stays as it ended
                report(writer.finish())  # the previous test's file, written while this test ran
                path = out / f"test_{test.test_no}.{args.format}"
                writer.submit(result, path, f"{label}: {len(result.time)} samples -> {path}")
            interrupts.check()
            report(writer.finish())
    finally:
        report(writer.close())
        line.finish()
    return 0


def _run_write_back(args: argparse.Namespace) -> int:
    """``kcrig run BOOK.xlsx --write-back [--into OTHER.xlsx]``: the tests run and their results
    written into the workbook (:func:`kcengine.writeback.flow.run_workbook`); the vehicle, FMU, result
    folder and format come from the book's Settings sheet. A line per log entry on stderr, the tests'
    outcomes and the file written on stdout; exit status 1 when a test failed."""
    from .writeback.flow import run_workbook

    clashing = [flag for flag, given in (("--fmu", args.fmu is not None), ("--vehicle", args.vehicle is not None),
                                         ("--out", args.out != "out"), ("--format", args.format != "csv"))
                if given]
    if clashing:
        raise KcrigError(f"{', '.join(clashing)}: with --write-back the workbook's Settings sheet says which "
                         "vehicle, FMU, result folder and format to use; set them there")

    def shown(line: str) -> None:
        if not args.quiet:
            print(f"kcrig: {line}", file=sys.stderr, flush=True)

    report = run_workbook(args.workbook, into=args.into, tests=args.tests, jobs=args.jobs, progress=shown,
                          report=args.report)
    for test in report.tests:
        detail = f"-> {test.result_file}" if test.status == "ok" else test.message
        print(f"{test.test_no:>6}  {test.status:<6}  {detail}")
    if report.note:
        print(f"kcrig run: {report.note}", file=sys.stderr)
    print(f"results written into {report.path}")
    if report.report is not None:
        print(f"report written to {report.report}")
    if args.summary:
        print_summary(report.summary)
    return 1 if report.failed else 0


_AXLE_NAMES = {"F": "Front axle", "R": "Rear axle"}


def print_summary(rows: Sequence[Any]) -> None:
    """The Summary sheet's rows (:class:`kcengine.writeback.summary.SummaryRow`) as a text table, one
    block per axle: metric [unit], left, right, axle, total and the test it came from."""
    def cell(value: float | None) -> str:
        return "" if value is None else f"{value:.4g}"

    for axle in dict.fromkeys(r.axle for r in rows):
        block = [r for r in rows if r.axle == axle]
        names = [f"{r.metric} [{r.unit}]" for r in block]
        width = max(len(n) for n in names)
        print(f"\n{_AXLE_NAMES.get(axle, axle)}")
        print(f"  {'metric':<{width}}  {'left':>10}  {'right':>10}  {'axle':>10}  {'total':>10}  test")
        for name, r in zip(names, block):
            print(f"  {name:<{width}}  {cell(r.left):>10}  {cell(r.right):>10}  {cell(r.axle_value):>10}  "
                  f"{cell(r.total):>10}  {r.test}")


def _run_jobs(args: argparse.Namespace) -> int:
    """``kcrig run --jobs N``: the tests in N worker processes (:mod:`kcengine.run.pool`), which load the
    FMU while the workbook is read and write the result files. A line per test as it finishes (``[k/n]``
    counts the finished ones); a failed test is one error line and the others go on (exit status 1)."""
    from .run.pool import RigPool
    from .spec import create_tests

    failed = []
    with RigPool(_job_count(args), args.fmu, args.vehicle) as pool:
        tests = create_tests(args.tests, workbook=args.workbook)  # read while the workers start
        out = writable_folder(Path(args.out))
        paths = [out / f"test_{test.test_no}.{args.format}" for test in tests]
        line = _run_progress(args)
        line.unit = ""
        try:
            line.start(f"[0/{len(tests)}] tests done")
            for k, outcome in enumerate(pool.run(tests, paths, keep_results=False), 1):
                interrupts.check()
                label = f"[{k}/{len(tests)}] {outcome.test_no} {outcome.name}"
                line.finish()
                if outcome.ok:
                    print(f"{label}: {outcome.samples} samples -> {outcome.path}", flush=True)
                else:
                    failed.append(outcome.test_no)
                    print(f"kcrig run: error: test {outcome.test_no} {outcome.name}: {outcome.message}",
                          file=sys.stderr, flush=True)
                line.start(f"[{k}/{len(tests)}] tests done", k, len(tests))
        finally:
            line.finish()
    if failed:
        print(f"kcrig run: {len(failed)} of {len(tests)} tests failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


def _cmd_metrics(args: argparse.Namespace) -> int:
    import pandas as pd

    from .analysis.metrics import suite_metrics

    resultfiles = _lazy("resultfiles")
    if args.out is not None:
        writable_file(args.out)
    results = {}
    for path in args.results:
        try:
            result = resultfiles.load(path)
        except OSError as exc:
            print(f"kcrig metrics: error: {path}: {exc.strerror or exc}", file=sys.stderr)
            return 1
        label = str(result.metadata.get("test_no") or path.stem)
        results[label if label not in results else str(path)] = result
    frame = suite_metrics(results)
    if frame.empty:
        for label, result in results.items():
            print(f"{label}: no metrics (test {result.metadata.get('test_no', '?')}, phases "
                  f"{', '.join(result.phases) or 'none'})")
        return 0
    if args.out is not None:
        _write_table(frame, args.out)
        print(f"metrics -> {args.out}")
    if len(results) == 1:
        frame = frame.drop(columns="test")  # one file: the table as before
    with pd.option_context("display.max_rows", None, "display.width", 250, "display.max_colwidth", 120):
        print(frame.to_string(index=False, float_format=_format_value, na_rep="NaN"))
    return 0


def _cmd_compliance(args: argparse.Namespace) -> int:
    import pandas as pd

    from .analysis.compliance import compliance_matrix

    if args.out is not None:
        writable_file(args.out)
    with _lazy("VirtualKCTestRig")(args.fmu, vehicle=args.vehicle) as rig:
        cm = compliance_matrix(rig, args.axle, at=args.at)
    units = sorted(set(cm.units.to_numpy().ravel()))
    with pd.option_context("display.max_rows", None, "display.width", 250):
        print(f"compliance matrix, axle {args.axle}, loads at the {args.at} ({', '.join(units)}):")
        print(cm.matrix.to_string(float_format=lambda v: f"{v:.4g}"))
        if args.at == "wheel centre":
            print(f"asymmetry max|C - C^T| / max|C| (SI): {cm.asymmetry:.3g}")
        print(cm.derived().to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    if args.out is not None:
        rows = [(c, r, lc, load, cm.matrix.loc[(c, r), (lc, load)], cm.units.loc[(c, r), (lc, load)])
                for c, r in cm.matrix.index for lc, load in cm.matrix.columns]
        table = pd.DataFrame(rows, columns=["corner", "response", "load corner", "load", "value", "unit"])
        _write_table(table, args.out)
        print(f"compliance matrix -> {args.out}")
    return 0


# ---------------------------------------------------------------------------------------------- kcrig compare
COMPARE_OUT_OF_BAND = 3
"""Exit status of ``kcrig compare`` when a metric is outside its tolerance band."""


def _compared_test(args: argparse.Namespace, simulated: Any) -> Any:
    """The test a comparison is of: the one the result carries (its Tests row as it ran), or with
    --test / --workbook that row of the workbook."""
    from .spec import CreateKCTest
    from .spec.kctest import KCTest

    if args.test is None and args.workbook is None and "test_spec" in simulated.metadata:
        return KCTest.from_result(simulated)
    test_no = args.test or simulated.metadata.get("test_no")
    if not test_no:
        raise KcrigError(f"{args.result}: the result names no test (metadata test_no); give --test")
    return CreateKCTest(test_no, args.workbook)


def _cmd_compare(args: argparse.Namespace) -> int:
    import pandas as pd

    from .correlation.compare import compare
    from .correlation.measurement import read_measurement
    from .correlation.tolerance import read_bands
    from .measurement_sampling import sampling_of

    for option in ("out", "channels_out"):
        if getattr(args, option) is not None:
            writable_file(getattr(args, option), "--" + option.replace("_", "-"))
    simulated = _lazy("resultfiles").load(args.result)
    test = _compared_test(args, simulated)
    measured = read_measurement(args.measurement, args.map, **sampling_of(args, test)).result
    bands = read_bands(args.tolerances) if args.tolerances is not None else None
    result = compare(measured, simulated, test, bands=bands)
    print(f"test {test.test_no} {test.name}: {result.alignment.describe()}")
    table = result.metrics_table()
    shown = table.assign(metric=table["metric"] + " [" + table["unit"] + "]").drop(columns=["test", "unit",
                                                                                           "allowed"])
    with pd.option_context("display.max_rows", None, "display.width", 250, "display.max_colwidth", 80):
        print(shown.to_string(index=False, float_format=_format_value, na_rep="NaN"))
    if args.out is not None:
        _write_table(table, args.out)
        print(f"metrics table -> {args.out}")
    if args.channels_out is not None:
        _write_table(result.channel_table(), args.channels_out)
        print(f"channel table -> {args.channels_out}")
    out = result.out_of_band
    if out:
        print(f"{len(out)} metric{'s' if len(out) != 1 else ''} out of band: "
              + "; ".join(f"{m.metric} {m.location}" for m in out))
        return COMPARE_OUT_OF_BAND
    print("every metric within its band")
    return 0


def _add_compare_parser(sub: Any) -> None:
    cmp = sub.add_parser(
        "compare", help="compare a measurement with the simulated result of the same test (metrics, bands)",
        description="Align MEASUREMENT with RESULT by the test's excitation (shift, sample rate, loops), then "
                    "print the K&C metrics of both with delta (simulated - measured), delta %, the tolerance "
                    "band and a flag (ok, OUT, n/a). Exit status: 0 when every metric is within its band, "
                    f"{COMPARE_OUT_OF_BAND} when one or more are out of band, 1 on an error.")
    cmp.add_argument("measurement", type=Path,
                     help="the measurement: a kcrig result file, or a rig's file read with --map")
    cmp.add_argument("result", type=Path, help="the simulated kcrig result file (csv, xml, mat or mf4) of the test")
    cmp.add_argument("--map", type=Path, default=None, help="channel map of the measurement (its channels to kcrig's)")
    from .measurement_sampling import add_sampling_options

    add_sampling_options(cmp)
    cmp.add_argument("--test", default=None, help="test number (default: the test the result carries)")
    cmp.add_argument("--workbook", type=Path, default=None,
                     help="test-spec workbook the test is read from (default: the test the result carries, "
                          "else workbooks/KC_TestSpec.xlsx)")
    cmp.add_argument("--tolerances", type=Path, default=None,
                     help="tolerance bands: a CSV or a workbook with a sheet Tolerances (metric, location, abs, rel) "
                          "over the defaults (kcengine/data/tolerances.csv)")
    cmp.add_argument("--out", type=Path, default=None, help="also write the metrics table as CSV")
    cmp.add_argument("--channels-out", type=Path, default=None,
                     help="also write the per-channel table (RMS and largest error, gradients, hysteresis) as CSV")
    cmp.set_defaults(func=_cmd_compare)


def _cmd_channels(args: argparse.Namespace) -> int:
    import pandas as pd

    from .channels import CHANNELS

    frame = CHANNELS.to_dataframe()
    if args.csv:
        frame.to_csv(sys.stdout)
        return 0
    columns = ["name", "rig_name", "unit", "fmu_variable", "setup_variable", "on_request"]
    with pd.option_context("display.max_rows", None, "display.width", 200, "display.max_colwidth", 60):
        print(frame[columns].to_string())
    return 0


def _jobs(text: str) -> int | None:
    """``--jobs``: a whole number >= 1, or ``auto`` (None: see :func:`_job_count`)."""
    if text == "auto":
        return None
    try:
        jobs = int(text)
    except ValueError:
        jobs = 0
    if jobs < 1:
        raise argparse.ArgumentTypeError(
            f"expected 'auto' or a whole number of worker processes >= 1, got {text!r}")
    return jobs


def _job_count(args: argparse.Namespace) -> int:
    """The worker processes of ``kcrig run``: ``--jobs``, or for ``auto`` the CPUs this process may run
    on; never more than the tests named (without ``--tests`` their number is known only once the
    workbook is read, which the workers' start overlaps)."""
    if args.tests is not None and len(args.tests) == 1:
        return 1  # the pool's imports (multiprocessing, ~10 ms) spared
    if args.jobs is None:
        from .run.processes import default_jobs

        jobs = default_jobs()
    else:
        jobs = args.jobs
    return min(jobs, len(args.tests)) if args.tests else jobs


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="kcrig", description="kcrig virtual K&C test rig")
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser(
        "demo", help="run set-up, bounce and roll on the example vehicle; print a K&C summary"
    )
    demo.add_argument("--out", default="out", help="folder for the result CSV files (default: out)")
    demo.add_argument(
        "--fmu", type=Path, default=None, help="FMU file (default: $KCRIG_FMU or fmu/build/VirtualKCRig.fmu)"
    )
    demo.add_argument(
        "--vehicle", type=Path, default=None, help="vehicle file (default: the FMU's example vehicle)"
    )
    demo.add_argument("--sample-rate", type=float, default=100.0, help="sample rate in Hz (default: 100)")
    demo.add_argument(
        "--period", type=float, default=45.0, help="bounce and roll cycle period in s (default: 45)"
    )
    demo.add_argument(
        "--kinematic", action="store_true",
        help="every bushing, the top mount and the tie rods ideal joints (kinematics without compliance)",
    )
    demo.set_defaults(func=_cmd_demo)
    lst = sub.add_parser("list", help="list the tests of a test-spec workbook")
    lst.add_argument("workbook", type=Path, nargs="?", default=None,
                     help="workbook (default: workbooks/KC_TestSpec.xlsx)")
    lst.set_defaults(func=_cmd_list)
    run = sub.add_parser("run", help="run tests of a test-spec workbook and write their results")
    run.add_argument("workbook", type=Path, help="test-spec workbook (.xlsx)")
    run.add_argument("--tests", nargs="+", default=None,
                     help="test numbers, e.g. 1.1 4.1 5.1 (default: every test of the workbook, in row order)")
    run.add_argument("--out", default="out", help="folder for the result files (default: out)")
    run.add_argument("--format", default="csv", choices=["csv", "xml", "mat", "mf4"], help="result file format")
    run.add_argument("--fmu", type=Path, default=None, help="FMU file (default: fmu/build/VirtualKCRig.fmu)")
    run.add_argument("--vehicle", type=Path, default=None, help="vehicle file (default: the FMU's example)")
    run.add_argument("-j", "--jobs", type=_jobs, default=None, metavar="N|auto",
                     help="run the tests side by side in N worker processes (default: auto, the usable "
                          "CPUs, at most one per test; 1: in this process, in order)")
    run.add_argument("--geometry", action="store_true", help="also record the geometry channels (each rigid "
                     "body's pose, for 'kcrig view'); the tests then run in this process, one after another")
    shown = run.add_mutually_exclusive_group()
    shown.add_argument("-q", "--quiet", action="store_true", help="no progress line on stderr")
    shown.add_argument(
        "--progress", action="store_true", help="progress line on stderr even when it is not a terminal"
    )
    back = run.add_argument_group("write-back into the workbook")
    back.add_argument("--write-back", action="store_true",
                      help="write the results into the workbook: a channel sheet and a charts sheet per test, the "
                           "Summary, Metrics and Log sheets, each row's Status (rows: --tests, else those marked x in "
                           "the Run column, else all; vehicle, FMU and result files as its Settings sheet says)")
    back.add_argument("--into", type=Path, default=None, metavar="OTHER.xlsx",
                      help="with --write-back: write into this copy and leave the workbook as it is")
    back.add_argument("--summary", action="store_true",
                      help="with --write-back: print the K&C summary written to the Summary sheet (per axle)")
    back.add_argument("--report", action="store_true",
                      help="with --write-back: also write the printed PDF report of the tests run (the Settings "
                           "sheet's Report file, else '<workbook> report.pdf' beside the workbook written); rows "
                           "naming a measurement are drawn beside it and their metrics compared")
    run.set_defaults(func=_cmd_run)
    met = sub.add_parser("metrics", help="print the K&C metrics of result files (csv, xml, mat or mf4) as one table")
    met.add_argument("results", type=Path, nargs="+", help="result files (one row group per test)")
    met.add_argument("--out", type=Path, default=None, help="also write the table as CSV to this file")
    met.set_defaults(func=_cmd_metrics)
    comp = sub.add_parser("compliance", help="print an axle's compliance matrix at set-up (as in Adams/Car)")
    comp.add_argument("--axle", default="F", choices=["F", "R"], help="axle (default: F)")
    comp.add_argument("--at", default="wheel centre", choices=["wheel centre", "contact patch"],
                      help="where the loads act (default: wheel centre)")
    comp.add_argument("--out", type=Path, default=None, help="also write the matrix as CSV (one row per entry)")
    comp.add_argument("--fmu", type=Path, default=None, help="FMU file (default: fmu/build/VirtualKCRig.fmu)")
    comp.add_argument("--vehicle", type=Path, default=None, help="vehicle file (default: the FMU's example)")
    comp.set_defaults(func=_cmd_compliance)
    channels = sub.add_parser("channels", help="print the channel table")
    channels.add_argument("--csv", action="store_true", help="print as CSV")
    channels.set_defaults(func=_cmd_channels)
    _add_compare_parser(sub)
    from .design.command import (  # no numpy or scipy here: they come with the run
        add_doe_parser,
        add_tune_parser,
    )

    add_doe_parser(sub, _jobs)
    add_tune_parser(sub, _jobs)
    # kcrig addin build|install: the Excel add-in's commands live with the add-in (kcengine/addin).
    from .addin.commands import add_addin_parser

    add_addin_parser(sub)
    from .report.command import add_report_parser

    add_report_parser(sub)
    from .view.command import add_view_parser

    add_view_parser(sub)
    return parser


class _BelowError(logging.Filter):
    """Lets FMU warnings through; errors reach the user in the exception message instead."""

    def filter(self, record: logging.LogRecord) -> bool:
        return record.levelno < logging.ERROR


class _StderrHandler(logging.StreamHandler):
    """The CLI's log handler: clears a progress line on stderr before writing a message."""

    progress: ProgressLine | None = None

    def emit(self, record: logging.LogRecord) -> None:
        if self.progress is not None:
            self.progress.clear()
        super().emit(record)


def _setup_logging() -> logging.Handler:
    handler = _StderrHandler(sys.stderr)
    handler.setLevel(logging.WARNING)
    handler.addFilter(_BelowError())
    handler.setFormatter(logging.Formatter("kcrig: %(message)s"))
    logging.getLogger("kcengine").addHandler(handler)
    return handler


def _os_error(exc: OSError) -> str:
    name = exc.filename if exc.filename is not None else ""
    return f"{name}: {exc.strerror}" if name and exc.strerror else str(exc)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status (1 on an error, 130 on Ctrl-C, 143 on SIGTERM).

    After a SIGTERM, SIGTERM stays ignored when this returns (the caller is about to exit with 143; a
    service manager's repeated SIGTERM must not turn that into death by signal)."""
    args = build_parser().parse_args(argv)
    handler = _setup_logging()
    previous = interrupts.install()  # Ctrl-C and SIGTERM noted, so that one Python loses still stops the run
    terminated = False
    try:
        return int(args.func(args))
    except KcrigError as exc:
        print(f"kcrig {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # output piped into e.g. head
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 -- stays open until exit, as Python's docs advise
        return 0
    except OSError as exc:  # a file named on the command line, or the out folder, failing mid-run
        print(f"kcrig {args.command}: error: {_os_error(exc)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"kcrig {args.command}: interrupted (Ctrl-C); unfinished results not written", file=sys.stderr)
        return 130
    except Terminated:
        print(f"kcrig {args.command}: terminated (SIGTERM); unfinished results not written", file=sys.stderr)
        terminated = True
        return 143
    finally:
        # After a SIGTERM it stays ignored: a second one while the interpreter shuts down would
        # otherwise kill the process (status -15 instead of 143) after the message was printed.
        interrupts.restore(previous, keep_sigterm_ignored=terminated)
        logging.getLogger("kcengine").removeHandler(handler)
