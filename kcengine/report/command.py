"""The ``kcrig report`` command: result files (or folders of them) into the printed PDF report.

Registered by :mod:`kcengine.cli`; matplotlib is imported only when the command runs, so that
``kcrig --help`` stays fast.
"""

from __future__ import annotations

import argparse
import re
import sys
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import KcrigError
from ..progress import ProgressLine

if TYPE_CHECKING:
    from .content import ReportTest

__all__ = ["add_report_parser", "result_paths"]


def _natural(test_no: str) -> tuple:
    """``1.10`` after ``1.9``: digits compare as numbers."""
    return tuple(int(p) if p.isdigit() else p for p in re.split(r"(\d+)", test_no))


def result_paths(given: list[Path]) -> list[Path]:
    """The result files named, a folder standing for the result files in it (csv, xml, mat, mf4, by
    name); KcrigError for a path that does not exist or a folder without result files."""
    from ..results.files import FORMATS

    out: list[Path] = []
    for path in given:
        if path.is_dir():
            found = sorted((p for p in path.iterdir() if p.suffix.lower() in FORMATS and not p.name.startswith(".")),
                           key=lambda p: _natural(p.stem))
            if not found:
                raise KcrigError(f"{path}: expected result files ({', '.join(FORMATS)}) in this folder, found none")
            out += found
        elif path.is_file():
            out.append(path)
        else:
            raise KcrigError(f"{path}: expected a result file or a folder of them; it does not exist")
    return out


def _measurement_args(given: list[str], test_numbers: list[str]) -> list[tuple[str | None, Path]]:
    """``[TEST=]FILE`` arguments -> (test number, or None when the file names its own test, path); a
    KcrigError for a test number that none of the results has."""
    out: list[tuple[str | None, Path]] = []
    for text in given:
        test_no, sep, rest = text.partition("=")
        if sep and not Path(text).exists():
            if test_no not in test_numbers:
                raise KcrigError(f"--measurement {text}: expected the number of a test in the results "
                                 f"({', '.join(test_numbers)}), got {test_no!r}")
            out.append((test_no, Path(rest)))
        else:
            out.append((None, Path(text)))
    return out


def _cmd_report(args: argparse.Namespace) -> int:
    from ..results.files import load
    from ..spec.kctest import KCTest
    from .content import compared_test, report_test
    from .pdf import write_report

    paths = result_paths(args.results)
    results = []
    line = ProgressLine(sys.stderr, unit="")
    line.start("reading results", 0, len(paths))
    try:
        for k, path in enumerate(paths, 1):
            results.append(load(path))
            line.update(k, len(paths))
    finally:
        line.finish()
    numbers = [str(r.metadata.get("test_no", "")) for r in results]
    wanted = _measurement_args(args.measurement, numbers)
    compared: dict[int, ReportTest] = {}
    if wanted:
        from ..correlation.compare import compare
        from ..correlation.measurement import read_measurement
        from ..correlation.tolerance import read_bands
        from ..measurement_sampling import sampling_of

        bands = read_bands(args.tolerances) if args.tolerances is not None else None
        for named, path in wanted:
            if named is not None and numbers.count(named) == 1:  # its test known: its loops' duration too
                sampling = sampling_of(args, KCTest.from_result(results[numbers.index(named)]))
            else:
                sampling = sampling_of(args, None) if args.sample_rate is not None else {}
            measurement = read_measurement(path, args.map, **sampling)
            test_no = named if named is not None else str(measurement.result.metadata.get("test_no", ""))
            if test_no not in numbers:
                raise KcrigError(f"--measurement {path}: the file names no test of the results; give it as "
                                 f"TEST={path} (tests: {', '.join(numbers)})")
            at = [k for k, no in enumerate(numbers) if no == test_no]
            if len(at) > 1:  # two cars' results of one test: which one the measurement is of is not ours to guess
                raise KcrigError(f"--measurement {path}: {len(at)} of the results are test {test_no} ("
                                 + ", ".join(str(paths[k]) for k in at) + "); report one of them at a time")
            result = results[at[0]]
            test = KCTest.from_result(result)
            comparison = compare(measurement.result, result, test, bands=bands)
            compared[at[0]] = compared_test(comparison, test, measurement={"source": str(path),
                                                                           "sha256": measurement.sha256})
            print(f"test {test_no}: {len(comparison.out_of_band)} metric(s) out of band")
    tests = [compared[k] if k in compared else report_test(r) for k, r in enumerate(results)]
    if args.picture is not None:
        pictured = report_test(load(args.picture))
        if pictured.car is None:
            raise KcrigError(f"--picture {args.picture}: expected a result with its geometry (run it with "
                             "'kcrig run --geometry'), got one without")
        tests[0] = replace(tests[0], car=pictured.car, car_caption=pictured.car_caption)
    written = write_report(tests, args.output, paper=args.paper, title=args.title)
    print(f"report: {len(tests)} tests ({len(compared)} compared with a measurement) -> {written}")
    return 0


def add_report_parser(sub: argparse._SubParsersAction) -> None:
    """Add ``report`` to the CLI's subcommands."""
    rep = sub.add_parser(
        "report", help="write the printed K&C report (PDF) of result files",
        description="The printed K&C report of result files: a cover (vehicle, tests, date, kcrig version, the "
                    "FMU's and vehicle file's checksums), the K&C metrics table, one page of standard plots per "
                    "test and notes; A4 or Letter, fonts embedded.")
    rep.add_argument("results", type=Path, nargs="+", help="result files (csv, xml, mat, mf4) or folders of them")
    rep.add_argument("-o", "--output", type=Path, required=True, metavar="REPORT.pdf", help="the PDF to write")
    rep.add_argument("--paper", choices=["a4", "letter"], default="a4", help="paper size (default: a4)")
    rep.add_argument("--title", default=None, help="the report's title (default: 'K&C report', or 'K&C "
                                                  "correlation report' with measurements)")
    rep.add_argument("--measurement", action="append", default=[], metavar="[TEST=]FILE",
                     help="a measurement of one of the tests, drawn beside it and its metrics compared (repeat "
                          "for more tests); TEST= names the test (not needed for a kcrig result file)")
    rep.add_argument("--picture", type=Path, default=None, metavar="RESULT",
                     help="a result run with its geometry ('kcrig run --geometry'): the car on the rig at its "
                          "set-up, drawn on the cover (default: the first of RESULTS that has its geometry)")
    rep.add_argument("--map", type=Path, default=None,
                     help="channel map of the measurements (default: workbooks/channel_map_spmm.csv)")
    from ..measurement_sampling import add_sampling_options

    add_sampling_options(rep)
    rep.add_argument("--tolerances", type=Path, default=None,
                     help="tolerance bands: a CSV or a workbook with a Tolerances sheet, over the defaults")
    rep.set_defaults(func=_cmd_report)
