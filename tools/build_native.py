#!/usr/bin/env python3
"""Build kcengine's C step loop: kcengine/native/steploop.c, numtext.c and columntext.c -> kcengine/native/libkcsteploop.so,
and the workbook writer's sheet rows: sheetxml.c and numtext.c -> kcengine/native/libkcsheetxml.so.

Usage::

    python tools/build_native.py [--force] [--sanitize] [-o OUTPUT]

Compiles with ``gcc -std=c99 -O2 -fPIC -shared -Wall -Wextra -Werror`` (``$CC`` if set); a library
newer than its source is not rebuilt unless ``--force``. ``--sanitize`` adds
``-g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all`` and needs
``-o`` (the package's own library stays a release build); load it with the ASan runtime first::

    LD_PRELOAD="$(gcc -print-file-name=libasan.so)" ASAN_OPTIONS=detect_leaks=0 python my_script.py

kcengine builds the library by itself on first use when it is missing or stale; this script does it
ahead of time (scripts/bootstrap.sh). Exit status 0 on success, 1 with the compiler output on failure.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from kcengine.native import LIBRARY, SOURCES, NativeBuildError, build, load_library  # noqa: E402

SANITIZE_FLAGS = ("-g", "-fno-omit-frame-pointer", "-fsanitize=address,undefined", "-fno-sanitize-recover=all")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--force", action="store_true", help="rebuild even when the library is up to date")
    ap.add_argument("--sanitize", action="store_true", help="build with -fsanitize=address,undefined")
    ap.add_argument("-o", "--output", type=Path, default=None, help=f"default {LIBRARY.relative_to(ROOT)}")
    args = ap.parse_args(argv)
    if args.sanitize and args.output is None:
        ap.error("--sanitize needs -o OUTPUT")
    output = args.output or LIBRARY
    if not args.force and output.is_file() and output.stat().st_mtime >= max(p.stat().st_mtime for p in SOURCES):
        print(f"{output} is up to date")
        return 0 if args.sanitize else build_sheetxml(False)
    try:
        path = build(output, SANITIZE_FLAGS if args.sanitize else ())
        if not args.sanitize:
            load_library(path)  # the ABI check
    except NativeBuildError as exc:
        print(exc, file=sys.stderr)
        return 1
    print(f"built {path}")
    return 0 if args.sanitize else build_sheetxml(args.force)


def build_sheetxml(force: bool) -> int:
    """The workbook writer's C sheet rows (kcengine/native/sheetxml.c with numtext.c), its own library."""
    from kcengine.writeback.xlsx import native_rows

    library = native_rows.LIBRARY
    if not force and library.is_file() and library.stat().st_mtime >= max(p.stat().st_mtime for p in native_rows.SOURCES):
        print(f"{library} is up to date")
        return 0
    try:
        native_rows.load_library(native_rows.build(library))
    except native_rows.SheetXmlBuildError as exc:
        print(exc, file=sys.stderr)
        return 1
    print(f"built {library}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
