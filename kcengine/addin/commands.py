"""The ``kcrig addin build`` and ``kcrig addin install`` commands (their arguments and what they print).

Kept here rather than in :mod:`kcengine.cli`, which only registers them: the command line's other
commands do not grow with the add-in's options. The build and its libraries (lxml, pyOpenVBA) are
imported when a command runs, so that ``kcrig --help`` stays fast.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

__all__ = ["add_addin_parser"]


def _add_build_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--interpreter", action="append", default=[], metavar="PATH",
        help="the Python Excel runs (its config key INTERPRETER_WIN for a Windows path, INTERPRETER_MAC "
             "for a macOS path; give it twice for both; default: this Python on Windows and macOS)")
    parser.add_argument(
        "--pythonpath", default=None, metavar="FOLDERS",
        help="folders (;-separated) put on that Python's sys.path (default: this kcrig checkout)")


def _built(args: argparse.Namespace, out: Path) -> Path:
    from .build import build_addin

    built = build_addin(out, interpreters=args.interpreter, pythonpath=args.pythonpath)
    print(f"Built {built.path} (VBA modules: {', '.join(built.modules)})")
    for key, value in built.config:
        print(f"  {key} = {value}")
    return built.path


def _cmd_build(args: argparse.Namespace) -> int:
    _built(args, args.out)
    return 0


def _cmd_install(args: argparse.Namespace) -> int:
    import tempfile

    from .build import DEFAULT_OUT
    from .install import install_addin, xlstart_folder

    folder = args.to if args.to is not None else xlstart_folder()
    if args.source is not None:
        installed = install_addin(args.source, folder)
    elif folder is None:  # no Excel here: built where `kcrig addin build` puts it, to copy by hand
        installed = install_addin(_built(args, DEFAULT_OUT), None)
    else:
        # Built afresh into a scratch folder: the XLSTART copy never comes from a stale build.
        with tempfile.TemporaryDirectory(prefix="kcrig-addin-") as scratch:
            installed = install_addin(_built(args, Path(scratch) / DEFAULT_OUT.name), folder)
    for line in installed.messages:
        print(line)
    return 0


def add_addin_parser(sub: Any) -> None:
    """Register ``kcrig addin build|install`` on the command line's subparsers ``sub``."""
    from .build import DEFAULT_OUT

    addin = sub.add_parser("addin", help="build or install the Excel add-in (ribbon tab 'K&C Rig')")
    commands = addin.add_subparsers(dest="addin_command", required=True)
    build = commands.add_parser("build", help="build the add-in kcrig.xlam from the sources in addin/")
    build.add_argument("--out", type=Path, default=DEFAULT_OUT,
                       help=f"the add-in file to write (default: {DEFAULT_OUT})")
    _add_build_options(build)
    build.set_defaults(func=_cmd_build)
    install = commands.add_parser(
        "install", help="copy the add-in into Excel's XLSTART folder (or say where it goes)")
    install.add_argument("--from", dest="source", type=Path, default=None, metavar="XLAM",
                         help="an add-in built before (default: build it now)")
    install.add_argument("--to", type=Path, default=None, metavar="FOLDER",
                         help="the folder to copy it into (default: Excel's XLSTART folder)")
    _add_build_options(install)
    install.set_defaults(func=_cmd_install)
