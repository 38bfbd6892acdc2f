"""The FMU's win64 binary (cross-compiled with MinGW-w64 by fmu/build.py): it needs nothing beyond
Windows' own DLLs, exports what the linux64 one exports, and under wine runs the same test as the
linux64 binary does natively with the same results (tests/c/fmu_run.c, built for both).

Under a non-ASCII resource path (a user named Jürgen) the win64 binary still reads its vehicle file.

The two builds use different maths libraries (glibc, msvcrt), so the runs agree to the solver's
tolerance, not bit for bit: every Real variable within 1e-8 of its largest magnitude in the run.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import urllib.parse
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from tests.conftest import require_built
from tests.fmu_harness import FMU_PATH

ROOT = Path(__file__).resolve().parents[1]
GEN = ROOT / "fmu" / "build" / "gen"
SETUP = "bash scripts/bootstrap.sh (installs MinGW-w64 and wine64, then builds the FMU)"


def _tool(*names: str) -> str:
    for name in names:
        found = shutil.which(name) or (name if os.path.isabs(name) and os.access(name, os.X_OK) else None)
        if found:
            return found
    pytest.fail(f"{names[0]} was not found: run {SETUP}")


@pytest.fixture(scope="module")
def fmu_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    out = tmp_path_factory.mktemp("fmu")
    with zipfile.ZipFile(FMU_PATH) as z:
        z.extractall(out)
    if not (out / "binaries" / "win64" / "VirtualKCRig.dll").is_file():
        pytest.fail(f"{FMU_PATH} has no binaries/win64/VirtualKCRig.dll: run {SETUP}")
    return out


def _c_code() -> Path:
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def test_the_dll_needs_only_windows_own_libraries_and_exports_the_fmi_functions(fmu_dir: Path) -> None:
    objdump = _tool("x86_64-w64-mingw32-objdump")
    info = subprocess.run([objdump, "-p", str(fmu_dir / "binaries" / "win64" / "VirtualKCRig.dll")],
                          capture_output=True, text=True, check=True).stdout
    imports = {m.lower() for m in re.findall(r"DLL Name: (\S+)", info)}
    assert imports and imports <= {"kernel32.dll", "msvcrt.dll"}, imports
    exported = set(re.findall(r"\]\s+(fmi2\w+)", info))
    nm = subprocess.run(["nm", "-D", "--defined-only", str(fmu_dir / "binaries" / "linux64" / "VirtualKCRig.so")],
                        capture_output=True, text=True, check=True).stdout
    linux = set(re.findall(r" T (fmi2\w+)", nm))
    assert len(linux) == 34 and exported == linux, sorted(linux ^ exported)  # FMI 2.0: 25 common + 9 co-simulation


def _values(text: str) -> np.ndarray:
    rows = [line.split() for line in text.splitlines() if not line.startswith("step")]
    return np.array([float(v) for _, v in rows])


def test_the_win64_binary_runs_under_wine_as_the_linux_one_runs(fmu_dir: Path, tmp_path: Path) -> None:
    source = ROOT / "tests" / "c" / "fmu_run.c"
    flags = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", f"-I{GEN}", f"-I{_c_code()}"]
    native, windows = tmp_path / "fmu_run", tmp_path / "fmu_run.exe"
    subprocess.run(["gcc", *flags, str(source), "-o", str(native), "-ldl", "-lm"], check=True)
    subprocess.run([_tool("x86_64-w64-mingw32-gcc"), *flags, "-static-libgcc", str(source), "-o", str(windows)],
                   check=True)
    steps, tolerance = "60", "1e-9"
    linux = subprocess.run([str(native), str(fmu_dir / "binaries" / "linux64" / "VirtualKCRig.so"),
                            (fmu_dir / "resources").as_uri(), steps, tolerance],
                           capture_output=True, text=True, timeout=300, check=False)
    assert linux.returncode == 0, linux.stderr
    wine = _tool("wine64", "/usr/lib/wine/wine64")
    env = dict(os.environ, WINEPREFIX=str(tmp_path / "wineprefix"), WINEDEBUG="-all")
    dll = "Z:" + str(fmu_dir / "binaries" / "win64" / "VirtualKCRig.dll").replace("/", "\\")
    resources = "file:///Z:" + (fmu_dir / "resources").as_posix()
    win = subprocess.run([wine, str(windows), dll, resources, steps, tolerance],
                         capture_output=True, text=True, timeout=600, check=False, env=env)
    assert win.returncode == 0, win.stderr[-3000:]
    a, b = _values(linux.stdout), _values(win.stdout)
    assert a.size == b.size > 1000
    n = b.size // (int(steps) + 1)
    a, b = a.reshape(-1, n), b.reshape(-1, n)
    # solver.residual is the residual measured at each accepted state: at a tolerance of 1e-9 (below the
    # round-off of the compliant car's residual, about 9e-9 N) that is round-off, which the two maths
    # libraries make differently; both stay at round-off level. Every other Real must agree.
    residual = next(v.valueReference for v in read_model_description(str(FMU_PATH)).modelVariables
                    if v.name == "solver.residual")
    assert np.all(a[:, residual] <= 1e-7) and np.all(b[:, residual] <= 1e-7)
    a, b = np.delete(a, residual, axis=1), np.delete(b, residual, axis=1)
    scale = np.abs(a).max(axis=0)
    assert np.all(np.abs(a - b) <= 1e-8 * scale + 1e-12), np.abs(a - b).max(axis=0).max()
    assert np.count_nonzero(np.ptp(a, axis=0) > 0) > 50  # the run moved the vehicle: many variables changed


def test_the_win64_binary_reads_its_resources_under_a_non_ascii_path(fmu_dir: Path, tmp_path: Path) -> None:
    """FMPy unpacks an FMU under the user's profile: a user named Jürgen gets a resource URI whose path
    is percent-encoded UTF-8. The binary decodes it and opens the vehicle file through the wide-character
    API (a narrow fopen reads the bytes in the ANSI code page and finds no such file)."""
    home = tmp_path / "Jürgen Müller" / "AppData" / "Temp"
    shutil.copytree(fmu_dir / "resources", home / "resources")
    source = ROOT / "tests" / "c" / "fmu_run.c"
    flags = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", f"-I{GEN}", f"-I{_c_code()}"]
    windows = tmp_path / "fmu_run.exe"
    subprocess.run([_tool("x86_64-w64-mingw32-gcc"), *flags, "-static-libgcc", str(source), "-o", str(windows)],
                   check=True)
    wine = _tool("wine64", "/usr/lib/wine/wine64")
    env = dict(os.environ, WINEPREFIX=str(tmp_path / "wineprefix"), WINEDEBUG="-all")
    dll = "Z:" + str(fmu_dir / "binaries" / "win64" / "VirtualKCRig.dll").replace("/", "\\")
    resources = "file:///Z:" + urllib.parse.quote((home / "resources").as_posix())
    assert "%C3%BC" in resources  # the URI FMPy would pass: UTF-8, percent-encoded
    win = subprocess.run([wine, str(windows), dll, resources, "2"], capture_output=True, text=True, timeout=600,
                         check=False, env=env)
    assert win.returncode == 0, win.stderr[-3000:]
    assert "cannot open" not in win.stderr
    values = _values(win.stdout)
    assert values.size > 100 and np.all(np.isfinite(values))
