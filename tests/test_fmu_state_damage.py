"""A damaged FMU state is refused with fmi2Error, never stepped out of bounds (fmu/src/state_check.c and
the state functions of fmi2_shim.c).

Two runs, each in a process of its own so that a crash shows as an exit status instead of taking the
test runner down:

- tests/c/test_state_check.c, built with every model source under AddressSanitizer and UBSan (any
  access out of bounds aborts it): named damages (an element's body index 100000, a corner's hub
  element 100000, counts past their tables, multiplier rows past the unknowns, pivots, switches,
  variable values, the clock, unterminated names, the header, the length), each refused by
  fmi2DeSerializeFMUstate and, in an in-memory state, by fmi2SetFMUstate; then random damages;
- tests/fmu_state_fuzz.py, the release FMU through FMPy: random damages of bytes, integers, the places
  where the state holds small integers, the header and the length, each restored and stepped.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import zipfile
from pathlib import Path

from tests.conftest import require_built
from tests.fmu_harness import FMU_PATH

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "fmu" / "src"
GEN = ROOT / "fmu" / "build" / "gen"
SAN_FLAGS = ["-std=c99", "-g", "-O1", "-fno-omit-frame-pointer", "-fsanitize=address,undefined",
             "-fno-sanitize-recover=all", "-Wall", "-Wextra", "-Werror"]


def _c_code() -> Path:
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def test_damaged_states_are_refused_under_sanitizers(tmp_path: Path) -> None:
    fmu = require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    with zipfile.ZipFile(fmu) as z:
        z.extractall(tmp_path / "fmu")
    exe = tmp_path / "test_state_check"
    sources = [str(p) for p in sorted(SRC.glob("*.c"))] + [str(p) for p in sorted(GEN.glob("*.c"))]
    subprocess.run(["gcc", *SAN_FLAGS, f"-I{SRC}", f"-I{GEN}", f"-I{_c_code()}",
                    str(ROOT / "tests" / "c" / "test_state_check.c"), *sources, "-lm", "-o", str(exe)], check=True)
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:halt_on_error=1", UBSAN_OPTIONS="print_stacktrace=1")
    env.pop("LD_PRELOAD", None)
    res = subprocess.run([str(exe), str(tmp_path / "fmu" / "resources"), "2000", "11"], capture_output=True,
                         text=True, env=env, timeout=900, check=False)
    out = res.stdout + res.stderr
    assert "AddressSanitizer" not in out and "runtime error" not in out, out[-4000:]
    assert res.returncode == 0, out[-4000:]
    summary = re.search(r"^(\d+) passed, (\d+) failed$", res.stdout, re.MULTILINE)
    assert summary and int(summary.group(2)) == 0 and int(summary.group(1)) >= 90, res.stdout[-3000:]
    assert "message: fmi2DeSerializeFMUstate: refused a damaged FMU state: element[0].bi = 100000: expected 0.." \
        in res.stdout
    fuzz = re.search(r"random damages: (\d+) cases, (\d+) refused, (\d+) restored and stepped", res.stdout)
    assert fuzz and int(fuzz.group(1)) == 2000 and int(fuzz.group(2)) > 200 and int(fuzz.group(3)) > 200


def test_fuzzed_states_never_crash_the_host_through_fmpy() -> None:
    fmu = require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    res = subprocess.run([sys.executable, "-m", "tests.fmu_state_fuzz", str(fmu), "1500", "5"], cwd=ROOT,
                         capture_output=True, text=True, env=env, timeout=900, check=False)
    assert res.returncode == 0, f"the host process ended with {res.returncode}:\n{res.stderr[-4000:]}"
    counts = json.loads(res.stdout.strip().splitlines()[-1])
    assert counts["cases"] == 1500 == counts["refused"] + counts["ran"]
    assert set(counts["kinds"]) == {"bytes", "integer", "index", "header", "length"}
    assert counts["refused"] > 300 and counts["ran"] > 300, counts
