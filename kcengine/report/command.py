"""The ``kcrig report`` command: result files (or folders of them) into the printed PDF report.

Registered by :mod:`kcengine.cli`; matplotlib is imported only when the command runs, so that
``kcrig --help`` stays fast.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from ..errors import KcrigError
from ..progress import ProgressLine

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


def _cmd_report(args: argparse.Namespace) -> int:
    from ..results.files import load
    from .content import report_test
    from .pdf import write_report

    paths = result_paths(args.results)
    tests = []
    line = ProgressLine(sys.stderr, unit="")
    line.start("reading results", 0, len(paths))
    try:
        for k, path in enumerate(paths, 1):
            tests.append(report_test(load(path)))
            line.update(k, len(paths))
    finally:
        line.finish()
    written = write_report(tests, args.output, paper=args.paper, title=args.title)
    print(f"report: {len(tests)} tests -> {written}")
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
    rep.add_argument("--title", default=None, help="the report's title (default: 'K&C report')")
    rep.set_defaults(func=_cmd_report)
