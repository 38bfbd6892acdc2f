"""``kcrig doe`` and ``kcrig tune``: a design of experiments and a fit from the command line.

    kcrig doe BOOK.xlsx --tests 4.1 5.1 --vehicle car.json \\
        --param front.spring.rate_N_per_mm=20:36 --param front.hardpoints.tierod_outer.z=290:310 \\
        --lhs 32 --jobs 2 -o doe.csv

The design is one of ``--factorial LEVELS``, ``--lhs N``, ``--sobol N`` over the ``--param`` ranges, or
``--table FILE.csv`` (a column per key, a row per variant). The table of metrics per variant
(:meth:`kcengine.design.DesignRun.table`) goes to the CSV file; stdout gets one line per failed variant
and a last line with the counts. Exit status 1 when a variant failed.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .parameters import DesignParameter

# Nothing heavy at import: the CLI adds this parser for every command, ``kcrig --help`` included.
__all__ = ["add_doe_parser", "add_tune_parser", "parse_param"]


def parse_param(text: str) -> DesignParameter:
    """``--param KEY=LOWER:UPPER[:log]`` as a :class:`DesignParameter` (bounds in the key's file unit)."""
    from .parameters import DesignParameter

    key, sep, rest = text.partition("=")
    parts = rest.split(":")
    if not sep or not key or len(parts) not in (2, 3) or (len(parts) == 3 and parts[2] not in ("linear", "log")):
        raise argparse.ArgumentTypeError(f"expected KEY=LOWER:UPPER or KEY=LOWER:UPPER:log, got {text!r}")
    try:
        lower, upper = float(parts[0]), float(parts[1])
    except ValueError:
        raise argparse.ArgumentTypeError(f"{key}: expected numbers for LOWER:UPPER, got {rest!r}") from None
    return DesignParameter(key, lower, upper, parts[2] if len(parts) == 3 else "linear")  # type: ignore[arg-type]


def add_doe_parser(sub: Any, jobs_type: Any) -> None:
    """The ``doe`` subcommand on the CLI's subparsers; ``jobs_type``: the CLI's ``--jobs`` parser."""
    doe = sub.add_parser(
        "doe", help="run a design of experiments over vehicle-file values; a table of K&C metrics per variant",
        description="Vary numeric vehicle-file values (--param KEY=LOWER:UPPER[:log], bounds in the key's file "
                    "unit; a point's coordinate as KEY.x/.y/.z) over a full factorial, Latin hypercube or Sobol "
                    "design, or a table of variants; run the chosen tests on every variant and write the K&C "
                    "metrics per variant as CSV. The vehicle file is not changed.")
    doe.add_argument("workbook", type=Path, help="test-spec workbook (.xlsx)")
    doe.add_argument("--tests", nargs="+", default=None, help="test numbers, e.g. 4.1 5.1")
    doe.add_argument("--vehicle", type=Path, default=None, help="the base vehicle file")
    doe.add_argument("--param", type=parse_param, action="append", default=[], metavar="KEY=LOWER:UPPER[:log]",
                     help="a design parameter (repeat for more)")
    kind = doe.add_mutually_exclusive_group(required=True)
    kind.add_argument("--factorial", type=int, metavar="LEVELS", help="full factorial, LEVELS values a parameter")
    kind.add_argument("--lhs", type=int, metavar="N", help="Latin hypercube of N variants")
    kind.add_argument("--sobol", type=int, metavar="N", help="scrambled Sobol sequence of N variants (a power of 2)")
    kind.add_argument("--table", type=Path, metavar="FILE.csv", help="the variants: a column per key, a row each")
    kind.add_argument("--sheet", action="store_true",
                      help="the workbook's DOE sheet defines the design, tests and car; the results go into its "
                           "'DOE results' sheet (or into --into's copy)")
    doe.add_argument("--into", type=Path, default=None, metavar="OTHER.xlsx",
                     help="with --sheet: write the results into this copy and leave the workbook as it is")
    doe.add_argument("--seed", type=int, default=0, help="seed of --lhs and --sobol (default: 0)")
    doe.add_argument("--fmu", type=Path, default=None, help="FMU file (default: fmu/build/VirtualKCRig.fmu)")
    doe.add_argument("-j", "--jobs", type=jobs_type, default=1, metavar="N|auto",
                     help="worker processes (default: 1, this process; auto: the usable CPUs)")
    spread = doe.add_mutually_exclusive_group()
    spread.add_argument("--dask", action="store_true",
                        help="run on Dask: a LocalCluster of --jobs worker processes on this machine")
    spread.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                        help="run on the Dask cluster of this scheduler (the FMU at the same path on its workers)")
    doe.add_argument("-o", "--out", type=Path, default=Path("doe.csv"), help="the table's CSV file (default: doe.csv)")
    _progress_options(doe)
    doe.set_defaults(func=_cmd_doe)


def _progress_options(parser: Any) -> None:
    shown = parser.add_mutually_exclusive_group()
    shown.add_argument("-q", "--quiet", action="store_true", help="no progress line on stderr")
    shown.add_argument("--progress", action="store_true", help="progress line on stderr even when it is not a terminal")


def _progress_line(args: argparse.Namespace, label: str) -> Any:
    """The command's progress line on stderr (a terminal only, unless --progress; never with --quiet),
    counting test runs."""
    from ..progress import ProgressLine, wants_progress

    line = ProgressLine(sys.stderr, enabled=wants_progress(sys.stderr, args.quiet, args.progress), unit="")
    line.start(label)
    return line


def _design(args: argparse.Namespace) -> Any:
    from . import doe
    from .parameters import DesignParameterError

    if args.table is not None:
        import pandas as pd

        if args.param:
            raise DesignParameterError("--table: the table's columns are the parameters; give no --param with it")
        try:
            frame = pd.read_csv(args.table)
        except (OSError, ValueError) as exc:
            raise DesignParameterError(f"--table {args.table}: expected a CSV file with a column per key, "
                                       f"a row per variant ({exc})") from None
        return doe.table_design(frame, where=f"--table {args.table}")
    if not args.param:
        raise DesignParameterError("expected at least one --param KEY=LOWER:UPPER")
    if args.factorial is not None:
        return doe.full_factorial(args.param, args.factorial)
    if args.lhs is not None:
        return doe.latin_hypercube(args.param, args.lhs, seed=args.seed)
    return doe.sobol(args.param, args.sobol, seed=args.seed)


def _cmd_doe(args: argparse.Namespace) -> int:
    from ..spec import create_tests
    from .doe import run_design
    from .parameters import DesignParameterError

    if args.sheet:
        if args.param or args.tests or args.vehicle:
            raise DesignParameterError("--sheet: the DOE sheet names the parameters, tests and car; give no --param, "
                                       "--tests or --vehicle with it")
        from ..writeback.doe_sheet import run_doe_sheet

        start = time.perf_counter()
        line = _progress_line(args, "DOE sheet: test runs")
        try:
            run, written = run_doe_sheet(args.workbook, into=args.into, jobs=args.jobs, dask=args.dask,
                                         scheduler=args.scheduler, progress=line.update)
        finally:
            line.finish()
        return _said(run, time.perf_counter() - start, written)
    if args.into is not None:
        raise DesignParameterError("--into: only with --sheet (the results then go into the copy's DOE results sheet)")
    if not args.tests or args.vehicle is None:
        raise DesignParameterError("expected --tests and --vehicle (or --sheet: the workbook's DOE sheet names them)")
    design = _design(args)
    tests = create_tests(args.tests, workbook=args.workbook)
    start = time.perf_counter()
    line = _progress_line(args, f"{design.kind} design, {len(design)} variants: test runs")
    try:
        run = run_design(design, tests, args.vehicle, fmu_path=args.fmu, jobs=args.jobs, dask=args.dask,
                         scheduler=args.scheduler, progress=line.update)
    finally:
        line.finish()
    return _said(run, time.perf_counter() - start, run.to_csv(args.out))


def _said(run: Any, seconds: float, path: Path) -> int:
    """A line per failed variant on stderr (its changes and message), the counts and the file on stdout;
    the exit status (1 when a variant failed)."""
    for variant, test, message in run.failures:
        changes = ", ".join(f"{k} = {v:g}" for k, v in run.design.changes(variant - 1).items())
        print(f"kcrig doe: variant {variant} ({changes}), test {test}: {message.splitlines()[0]}", file=sys.stderr)
    failed = len({v for v, _, _ in run.failures})
    print(f"{run.design.kind} design: {len(run.design)} variants x {len(run.tests)} tests in "
          f"{seconds:.1f} s, {failed} failed -> {path}")
    return 1 if failed else 0


def add_tune_parser(sub: Any, jobs_type: Any) -> None:
    """The ``tune`` subcommand on the CLI's subparsers; ``jobs_type``: the CLI's ``--jobs`` parser."""
    tune = sub.add_parser(
        "tune", help="fit vehicle-file values to measured channels or target K&C metrics; write the tuned car",
        description="Fit the --param values of the vehicle to the measured channels of --fit TEST=FILE "
                    "(a rig's file read with --map, or a kcrig result file; lined up with the simulation by "
                    "the test's excitation) and to the target metrics of --targets (CSV: test, metric, location, "
                    "value, tolerance). Prints the fitted values with 95 %% intervals, what the data cannot pin "
                    "down and the residuals; writes the tuned vehicle file (-o). The base file is not changed.")
    tune.add_argument("workbook", type=Path, help="test-spec workbook (.xlsx): the tests named by --fit and --targets")
    tune.add_argument("--vehicle", type=Path, default=None, help="the base vehicle file (required without --sheet)")
    tune.add_argument("--param", type=parse_param, action="append", default=[], metavar="KEY=LOWER:UPPER[:log]",
                      help="a parameter to fit (repeat for more); it starts at the vehicle's value")
    tune.add_argument("--fit", action="append", default=[], metavar="TEST=FILE",
                      help="a measurement of a test (repeat for more tests)")
    tune.add_argument("--channels", nargs="+", default=None, metavar="NAME",
                      help="the channels --fit compares, e.g. 'FL toe' 'FL camber' (default: FL and FR toe and camber)")
    tune.add_argument("--map", type=Path, default=None, help="channel map of the rig's files (default: SPMM names)")
    tune.add_argument("--targets", type=Path, default=None, metavar="FILE.csv",
                      help="target metrics: columns test, metric, location, value, tolerance")
    tune.add_argument("--fmu", type=Path, default=None, help="FMU file (default: fmu/build/VirtualKCRig.fmu)")
    tune.add_argument("-j", "--jobs", type=jobs_type, default=1, metavar="N|auto",
                      help="worker processes for the Jacobian's variants (default: 1)")
    tune.add_argument("-o", "--out", type=Path, default=None,
                      help="the tuned vehicle file to write (required without --sheet)")
    tune.add_argument("--sheet", action="store_true",
                      help="fit as the workbook's Tune sheet says (parameters, measurements, targets, the car and "
                           "the tuned file) and write its 'Tune results' sheet into the workbook")
    tune.add_argument("--into", type=Path, default=None, metavar="COPY.xlsx",
                      help="with --sheet: write the results into this copy, the workbook left as it is")
    tune.set_defaults(func=_cmd_tune)


def _targets(path: Path, tests: dict[str, Any]) -> list[Any]:
    import pandas as pd

    from .parameters import DesignParameterError
    from .tuning import MetricTarget

    try:
        frame = pd.read_csv(path, dtype={"test": str})
    except (OSError, ValueError) as exc:
        raise DesignParameterError(f"--targets {path}: expected a CSV file ({exc})") from None
    need = ["test", "metric", "location", "value", "tolerance"]
    missing = [c for c in need if c not in frame.columns]
    if missing:
        raise DesignParameterError(f"--targets {path}: expected columns {', '.join(need)}; missing {', '.join(missing)}")
    out = []
    for k, row in enumerate(frame.itertuples(index=False), 2):
        if row.test not in tests:
            raise DesignParameterError(f"--targets {path}, row {k}: test {row.test!r} is not in the workbook")
        try:
            out.append(MetricTarget(tests[row.test], str(row.metric), str(row.location), float(row.value),
                                    float(row.tolerance)))
        except (TypeError, ValueError):
            raise DesignParameterError(f"--targets {path}, row {k}: expected numbers for value and tolerance") from None
    return out


def _cmd_tune(args: argparse.Namespace) -> int:
    from ..correlation.measurement import read_measurement
    from ..run.rig import VirtualKCTestRig, run_test
    from ..spec import create_tests
    from ..vehicle import load_vehicle
    from .parameters import DesignParameterError
    from .tuning import ChannelFit, aligned, check_output, tune

    if getattr(args, "sheet", False):
        if args.param or args.fit or args.targets or args.vehicle or args.out:
            raise DesignParameterError("--sheet: the Tune sheet names the parameters, measurements, targets, car and "
                                       "output file; give no --param, --fit, --targets, --vehicle or -o with it")
        from ..writeback.tune_sheet import run_tune_sheet

        def stepped(evaluations: int, cost: float) -> None:
            print(f"kcrig tune: {evaluations} runs of the car, cost {cost:.6g}", file=sys.stderr, flush=True)

        found, written, car = run_tune_sheet(args.workbook, into=args.into, progress=stepped)
        print(found.table().to_string(index=False))
        print(f"{found.message}; {found.evaluations} runs; tuned vehicle -> {car}; results -> {written}")
        return 0
    if args.into is not None or args.vehicle is None or args.out is None:
        raise DesignParameterError("expected --vehicle and -o (or --sheet: the workbook's Tune sheet names them); "
                                   "--into only with --sheet")
    if not args.param:
        raise DesignParameterError("expected at least one --param KEY=LOWER:UPPER")
    pairs = []
    for text in args.fit:
        test_no, sep, file = text.partition("=")
        if not sep or not test_no or not file:
            raise DesignParameterError(f"--fit: expected TEST=FILE, got {text!r}")
        pairs.append((test_no, Path(file)))
    names = sorted({no for no, _ in pairs} | set(_target_tests(args.targets)))
    if not names:
        raise DesignParameterError("expected --fit TEST=FILE or --targets FILE.csv: nothing to fit to")
    tests = dict(zip(names, create_tests(names, workbook=args.workbook), strict=True))
    base = load_vehicle(args.vehicle)
    check_output(args.out, base, [args.workbook, *(file for _, file in pairs), *([args.targets] if args.targets else [])])
    channels = tuple(args.channels or ("FL toe", "FR toe", "FL camber", "FR camber"))
    fits = []
    with VirtualKCTestRig(args.fmu, vehicle=base) as rig:
        for test_no, file in pairs:
            measurement = read_measurement(file, args.map)
            fit = ChannelFit(tests[test_no], measurement.result, channels)
            fits.append(aligned(fit, run_test(rig, tests[test_no])))
    targets = _targets(args.targets, tests) if args.targets is not None else []

    def shown(evaluations: int, cost: float) -> None:
        print(f"kcrig tune: {evaluations} runs of the car, cost {cost:.6g}", file=sys.stderr, flush=True)

    found = tune(args.param, base, fits=fits, targets=targets, fmu_path=args.fmu, jobs=args.jobs, progress=shown)
    print(found.table().to_string(index=False))
    for line in found.unidentifiable:
        print(f"not pinned down by the data: {line}")
    print(found.residuals.to_string(index=False))
    path = found.save_vehicle(args.out, protect=[args.workbook, *(file for _, file in pairs)])
    print(f"{found.message}; {found.evaluations} runs; tuned vehicle -> {path}")
    return 0


def _target_tests(path: Path | None) -> list[str]:
    """The test numbers a targets file names (read again, checked, by :func:`_targets`)."""
    if path is None:
        return []
    import pandas as pd

    try:
        return sorted({str(t) for t in pd.read_csv(path, dtype={"test": str}).get("test", [])})
    except (OSError, ValueError):
        return []
