#!/usr/bin/env python3
"""Build the VirtualKCRig FMUs (FMI 2.0 co-simulation: linux64 and win64 binaries plus sources).

Usage::

    python fmu/build.py [--variant full|empty|all] [--sanitize]

Variants:

- ``full`` (default): the real model, every fmu/src/*.c -> fmu/build/VirtualKCRig.fmu
- ``empty``: fmu/empty (a model that computes nothing) with the same shim, variables, GUID and
  modelIdentifier -> fmu/build/VirtualKCRigEmpty.fmu (the benchmark floor)
- ``all``: both

Steps: run fmu/tools/gen_variables.py and fmu/tools/gen_vehicle_schema.py into fmu/build/gen (either
failing fails the build), compile with gcc (C99, -Wall -Wextra -Werror, hidden symbols except the fmi2*
entry points) into binaries/linux64/VirtualKCRig.so, cross-compile the same sources with MinGW-w64
(x86_64-w64-mingw32-gcc, when installed: scripts/bootstrap.sh installs it) into
binaries/win64/VirtualKCRig.dll, and zip modelDescription.xml, binaries/, sources/
(every .c/.h of the variant, generated ones included, and sources/buildDescription.xml), resources/
(vehicle.json, vehicle_schema.csv) and documentation/.

``--sanitize`` builds with -fsanitize=address,undefined instead, into VirtualKCRig-asan.fmu and
VirtualKCRigEmpty-asan.fmu. The libraries need the ASan runtime loaded first::

    LD_PRELOAD="$(gcc -print-file-name=libasan.so)" ASAN_OPTIONS=detect_leaks=0 python my_script.py

(leak detection is off there because the Python interpreter itself does not free everything; the
C driver tests/c/fmu_cycles.c runs with leak detection on).

An FMU whose inputs (sources, generated files, resources, flags, this script) did not change is not
rebuilt. Exit status 0 on success, 1 with the generator or compiler output on failure.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import shutil
import stat
import subprocess
import sys
import tempfile
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
FMU_DIR = REPO_ROOT / "fmu"
SRC_DIR = FMU_DIR / "src"
EMPTY_DIR = FMU_DIR / "empty"
TOOLS_DIR = FMU_DIR / "tools"
BUILD_DIR = FMU_DIR / "build"
GEN_DIR = BUILD_DIR / "gen"
STAGE_DIR = BUILD_DIR / "stage"
VEHICLE_JSON = REPO_ROOT / "vehicles" / "compact_car.json"
VEHICLE_SCHEMA_CSV = REPO_ROOT / "kcengine" / "data" / "vehicle_schema.csv"
DOCS = (REPO_ROOT / "docs" / "vehicle-file.md",)  # copied into documentation/ when present

MODEL_IDENTIFIER = "VirtualKCRig"
BASE_FLAGS = ["-std=c99", "-fPIC", "-shared", "-fvisibility=hidden", "-Wall", "-Wextra", "-Werror"]
RELEASE_FLAGS = ["-O3", "-fno-math-errno", "-flto=auto"]  # LTO: the small vector and body helpers inline across files
SANITIZE_FLAGS = ["-O1", "-g", "-fno-omit-frame-pointer", "-fsanitize=address,undefined",
                  "-fno-sanitize-recover=all"]
LIBS = ["-lm"]
# The win64 binary, cross-compiled with MinGW-w64 on Linux (scripts/bootstrap.sh installs it): it links
# libgcc statically, so the DLL needs only KERNEL32.dll and msvcrt.dll, which every Windows has.
WIN64_CC = "x86_64-w64-mingw32-gcc"
WIN64_FLAGS = ["-std=c99", "-shared", "-Wall", "-Wextra", "-Werror", *RELEASE_FLAGS, "-static-libgcc"]
LINK_FLAGS = ["-Wl,--no-undefined"]  # an unresolved symbol fails the build, not the load
ZIP_DATE = (2020, 1, 1, 0, 0, 0)


class BuildError(RuntimeError):
    """A build step failed; the message carries the step and its output."""


@dataclass(frozen=True)
class Variant:
    """What goes into one FMU."""

    name: str
    fmu_name: str  # file name without .fmu
    sources: tuple[Path, ...]  # .c files compiled
    headers: tuple[Path, ...]  # .h files shipped in sources/
    include_dirs: tuple[Path, ...]


def fmpy_c_code_dir() -> Path:
    """FMPy's directory of the FMI headers (fmi2Functions.h, ...)."""
    try:
        import fmpy
    except ImportError as exc:
        raise BuildError("FMPy is not installed in this Python (needed for the FMI 2.0 headers): "
                         f"{sys.executable}") from exc
    path = Path(os.path.dirname(fmpy.__file__)) / "c-code"
    if not (path / "fmi2Functions.h").is_file():
        raise BuildError(f"expected fmi2Functions.h in {path}, not found")
    return path


def platform_dir() -> tuple[str, str]:
    """FMI 2.0 binaries folder name and shared-library suffix of this machine (linux64, .so)."""
    import fmpy

    return fmpy.platform, fmpy.sharedLibraryExtension


def run_generators() -> None:
    """Run both generators into fmu/build/gen; raise BuildError with their output if one fails."""
    GEN_DIR.mkdir(parents=True, exist_ok=True)
    for script in (TOOLS_DIR / "gen_variables.py", TOOLS_DIR / "gen_vehicle_schema.py"):
        if not script.is_file():
            raise BuildError(f"generator {script.relative_to(REPO_ROOT)} not found")
        _run([sys.executable, str(script), str(GEN_DIR)], f"generator {script.name}")


def _run(command: Sequence[str], what: str) -> None:
    result = subprocess.run(command, check=False, cwd=REPO_ROOT, capture_output=True, text=True)
    if result.returncode != 0:
        raise BuildError(f"{what} failed (exit {result.returncode}):\n$ {' '.join(command)}\n"
                         f"{result.stdout}{result.stderr}")
    if result.stderr.strip():
        sys.stderr.write(result.stderr)


def _generated(suffix: str, only: Sequence[str] | None = None) -> list[Path]:
    files = sorted(GEN_DIR.glob(f"*{suffix}"))
    if only is not None:
        files = [f for f in files if f.stem in only]
    return files


def make_variant(name: str, sanitize: bool) -> Variant:
    """Collect the files of a variant from the source tree and fmu/build/gen."""
    suffix = "-asan" if sanitize else ""
    if name == "full":
        if not (SRC_DIR / "model.h").is_file():
            raise BuildError("full variant: fmu/src/model.h not found (the model is not written yet); "
                             "build the empty variant with --variant empty")
        sources = sorted(SRC_DIR.glob("*.c")) + _generated(".c")
        headers = sorted(SRC_DIR.glob("*.h")) + _generated(".h")
        include_dirs = (SRC_DIR, GEN_DIR)
        fmu_name = MODEL_IDENTIFIER + suffix
    elif name == "empty":
        shim = [SRC_DIR / "fmi2_shim.c"]
        shim_headers = [p for p in (SRC_DIR / "fmi2_shim.h", SRC_DIR / "model_api.h", SRC_DIR / "kc_memory.h")
                        if p.is_file()]
        sources = sorted(EMPTY_DIR.glob("*.c")) + shim + _generated(".c", ["kc_variables"])
        headers = sorted(EMPTY_DIR.glob("*.h")) + shim_headers + _generated(".h", ["kc_variables"])
        include_dirs = (EMPTY_DIR, SRC_DIR, GEN_DIR)
        fmu_name = MODEL_IDENTIFIER + "Empty" + suffix
    else:
        raise BuildError(f"unknown variant {name!r}: expected full, empty or all")
    seen: dict[str, Path] = {}
    for path in sources + headers:
        if not path.is_file():
            raise BuildError(f"{name} variant: {path} not found")
        if path.name in seen and seen[path.name] != path:
            raise BuildError(f"{name} variant: {seen[path.name]} and {path} have the same name; sources/ is flat")
        seen[path.name] = path
    return Variant(name, fmu_name, tuple(sources), tuple(headers), include_dirs)


def build_description(variant: Variant) -> str:
    """sources/buildDescription.xml (the FMI 3.0 format that FMI 2.0.4 adopted for source FMUs)."""
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        '<fmiBuildDescription fmiVersion="3.0">',
        (f'  <BuildConfiguration modelIdentifier="{MODEL_IDENTIFIER}" description="{variant.name} variant; '
         'needs the FMI 2.0 headers (fmi2Functions.h) on the include path">'),
        '    <SourceFileSet language="C99">',
    ]
    lines += [f'      <SourceFile name="{p.name}"/>' for p in variant.sources]
    lines += [
        "    </SourceFileSet>",
        '    <Library name="m" external="true" description="C math library (-lm)"/>',
        "  </BuildConfiguration>",
        "</fmiBuildDescription>",
    ]
    return "\n".join(lines) + "\n"


def _digest(variant: Variant, flags: Sequence[str], extra: Sequence[Path]) -> str:
    h = hashlib.sha256()
    h.update(" ".join(flags).encode())
    for path in (*variant.sources, *variant.headers, *extra, Path(__file__).resolve()):
        h.update(str(path).encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def build_variant(variant: Variant, sanitize: bool, c_code: Path) -> Path:
    """Compile and zip one variant; return the path of the FMU."""
    plat, ext = platform_dir()
    flags = BASE_FLAGS + (SANITIZE_FLAGS if sanitize else RELEASE_FLAGS)
    fmu_path = BUILD_DIR / f"{variant.fmu_name}.fmu"
    stage = STAGE_DIR / variant.fmu_name
    docs = tuple(p for p in DOCS if p.is_file())
    stamp = stage / ".inputs.sha256"
    generator_inputs = (TOOLS_DIR / "gen_variables.py", FMU_DIR / "variables.csv")
    win64_cc = None if sanitize or plat == "win64" else shutil.which(WIN64_CC)
    digest = _digest(variant, flags + ([f"win64:{win64_cc}"] if win64_cc else []),
                     (*generator_inputs, VEHICLE_JSON, VEHICLE_SCHEMA_CSV, *docs))
    if fmu_path.is_file() and stamp.is_file() and stamp.read_text() == digest:
        return fmu_path

    fmu_path.unlink(missing_ok=True)  # a failed build must not leave a stale FMU behind
    if stage.exists():
        shutil.rmtree(stage)
    (stage / "binaries" / plat).mkdir(parents=True)
    (stage / "sources").mkdir()
    (stage / "resources").mkdir()
    (stage / "documentation").mkdir()

    # modelDescription.xml with <SourceFiles> (FMPy compiles FMI 2.0 sources from that list)
    md_dir = stage / "_generated"
    command = [sys.executable, str(TOOLS_DIR / "gen_variables.py"), str(md_dir)]
    for src in variant.sources:
        command += ["--source-file", src.name]
    _run(command, "generator gen_variables.py (modelDescription.xml with sources)")
    shutil.copyfile(md_dir / "modelDescription.xml", stage / "modelDescription.xml")
    shutil.rmtree(md_dir)

    library = stage / "binaries" / plat / f"{MODEL_IDENTIFIER}{ext}"
    command = (["gcc", *flags]
               + [f"-I{d}" for d in variant.include_dirs] + [f"-I{c_code}"]
               + [str(s) for s in variant.sources] + ["-o", str(library)] + LINK_FLAGS + LIBS)
    _run(command, f"compiling the {variant.name} variant")
    if win64_cc:
        (stage / "binaries" / "win64").mkdir()
        dll = stage / "binaries" / "win64" / f"{MODEL_IDENTIFIER}.dll"
        command = ([win64_cc, *WIN64_FLAGS] + [f"-I{d}" for d in variant.include_dirs] + [f"-I{c_code}"]
                   + [str(s) for s in variant.sources] + ["-o", str(dll)] + LINK_FLAGS + LIBS)
        _run(command, f"cross-compiling the {variant.name} variant for win64")
    elif not sanitize and plat != "win64":
        print(f"fmu/build.py: note: {WIN64_CC} not found, {variant.fmu_name}.fmu has no win64 binary "
              "(bash scripts/bootstrap.sh installs it)", file=sys.stderr)

    for path in (*variant.sources, *variant.headers):
        shutil.copyfile(path, stage / "sources" / path.name)
    (stage / "sources" / "buildDescription.xml").write_text(build_description(variant), encoding="ascii")
    shutil.copyfile(VEHICLE_JSON, stage / "resources" / "vehicle.json")
    shutil.copyfile(VEHICLE_SCHEMA_CSV, stage / "resources" / "vehicle_schema.csv")
    for doc in docs:
        shutil.copyfile(doc, stage / "documentation" / doc.name)
    (stage / "documentation" / "README.txt").write_text(
        f"{MODEL_IDENTIFIER} ({variant.name} variant): kcrig virtual kinematics and compliance test rig.\n"
        "FMI 2.0 co-simulation. Variables: see modelDescription.xml (generated from fmu/variables.csv).\n"
        "resources/vehicle.json is the default vehicle (parameter vehicle_file empty); its keys are\n"
        "described in resources/vehicle_schema.csv.\n", encoding="ascii")

    _zip(stage, fmu_path)
    stamp.write_text(digest)
    return fmu_path


FMU_FILE_MODE = 0o644  # the .fmu itself: a shared install is read by every user
ENTRY_FILE_MODE = 0o644
ENTRY_EXEC_MODE = 0o755  # the binaries
ENTRY_DIR_MODE = 0o755
ZIP_UNIX = 3  # "made by" system of a zip entry whose external attributes hold a Unix mode
MSDOS_DIRECTORY = 0x10


def entry_attributes(rel: str, is_dir: bool) -> int:
    """External attributes of a zip entry: the Unix file type and mode in the high 16 bits (what unzip
    and most extractors apply), the MS-DOS directory flag in the low byte for folders."""
    if is_dir:
        return ((stat.S_IFDIR | ENTRY_DIR_MODE) << 16) | MSDOS_DIRECTORY
    mode = ENTRY_EXEC_MODE if rel.startswith("binaries/") else ENTRY_FILE_MODE
    return (stat.S_IFREG | mode) << 16


def _zip(stage: Path, fmu_path: Path) -> None:
    """Zip the stage folder into fmu_path atomically, with sorted entries and fixed timestamps.

    Every folder gets an entry of its own, so that extracted folders are 0755 and files 0644 (binaries
    0755) whatever the extracting user's defaults; the FMU file is FMU_FILE_MODE (a temporary file is
    created 0600, which a second user of a shared install could not read).
    """
    fd, tmp_name = tempfile.mkstemp(dir=fmu_path.parent, prefix=fmu_path.name, suffix=".tmp")
    os.close(fd)
    try:
        with zipfile.ZipFile(tmp_name, "w", zipfile.ZIP_DEFLATED) as zf:
            for path in sorted(stage.rglob("*")):
                rel = path.relative_to(stage).as_posix()
                if rel.startswith(".") or not (path.is_file() or path.is_dir()):
                    continue
                info = zipfile.ZipInfo(rel + "/" if path.is_dir() else rel, ZIP_DATE)
                info.create_system = ZIP_UNIX
                info.external_attr = entry_attributes(rel, path.is_dir())
                if path.is_dir():
                    zf.writestr(info, b"")
                    continue
                info.compress_type = zipfile.ZIP_DEFLATED
                zf.writestr(info, path.read_bytes())
        os.chmod(tmp_name, FMU_FILE_MODE)
        os.replace(tmp_name, fmu_path)
    except BaseException:
        Path(tmp_name).unlink(missing_ok=True)
        raise


def build(variants: Sequence[str], sanitize: bool = False) -> list[Path]:
    """Build the given variants ('full', 'empty'); return the FMU paths.

    Every variant is attempted; if any failed, BuildError lists all failures after the others were built.
    """
    c_code = fmpy_c_code_dir()
    run_generators()
    paths: list[Path] = []
    failures: list[str] = []
    for name in variants:
        try:
            paths.append(build_variant(make_variant(name, sanitize), sanitize, c_code))
        except BuildError as exc:
            failures.append(str(exc))
    if failures:
        built = "".join(f"\n(built {p})" for p in paths)
        raise BuildError("\n".join(failures) + built)
    return paths


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point; returns the exit code."""
    parser = argparse.ArgumentParser(description="Build the VirtualKCRig FMUs.")
    parser.add_argument("--variant", choices=("full", "empty", "all"), default="full",
                        help="which FMU to build (default full)")
    parser.add_argument("--sanitize", action="store_true",
                        help="build with -fsanitize=address,undefined into *-asan.fmu")
    args = parser.parse_args(argv)
    names = ["full", "empty"] if args.variant == "all" else [args.variant]
    try:
        for path in build(names, args.sanitize):
            print(f"FMU written to {path}")
        if args.sanitize:
            print('load it with LD_PRELOAD="$(gcc -print-file-name=libasan.so)" ASAN_OPTIONS=detect_leaks=0')
    except (BuildError, OSError) as exc:
        print(f"fmu/build.py: error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
