"""numtext.c's number text (kc_format_double through kc_format_column and kc_format_rows) against
Python: the text of every double is ``repr(x)`` (its shortest round-trip digits, David Gay's
algorithm in CPython) in the file's layout (no ".0" on integral values), and ``float(text)`` gives
the double back bit for bit; the powers-of-ten table and the fixed-point logarithms against exact
integer arithmetic; every value's text within KC_NUMTEXT_MAX bytes; all of it again under
AddressSanitizer and UndefinedBehaviorSanitizer (a child pytest, ``KCRIG_TEST_NUMTEXT_LIBRARY``).
"""

from __future__ import annotations

import ctypes
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from kcengine import native

REPO = Path(__file__).resolve().parents[1]
SOURCE = REPO / "kcengine" / "native" / "numtext.c"
LIBRARY_ENV = "KCRIG_TEST_NATIVE_LIBRARY"  # set in the sanitizer run of tests/test_engine_native_loop.py
ORACLE_VALUES = 10_000_000 if not os.environ.get(LIBRARY_ENV) else 1_000_000  # ASan: C ten times slower


@pytest.fixture(scope="module")
def lib():
    """The library under test: the package's own, or the sanitizer build in the child run."""
    path = os.environ.get(LIBRARY_ENV)
    loaded = native.load_library(path) if path else native.load()
    if loaded is None:
        pytest.fail(f"the native library is unavailable: {native.unavailable_reason()}")
    return loaded


def _python_text(values: np.ndarray) -> str:
    """The expected text, one value a line: repr without the ".0" of integral values (repr ends in
    ".0" for those only; '0.0' -> '0', '-0.0' -> '-0')."""
    return ("\n".join(map(repr, values.tolist())) + "\n").replace(".0\n", "\n")


def _c_text(lib, values: np.ndarray) -> str:
    return b"".join(bytes(c) for c in native.format_column(lib, values, 1, " ", "\n")).decode("ascii") + "\n"


def _bits(values: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(values, dtype=np.float64).view(np.uint64)


def _families(rng: np.random.Generator, total: int) -> list[tuple[str, np.ndarray]]:
    """About ``total`` doubles: any bit pattern, and the kinds results hold or where digits are hard."""
    n = total // 20
    every_power = np.concatenate([2.0 ** np.arange(-1074.0, 1024.0), 10.0 ** np.arange(-323.0, 309.0)])
    power_bits = _bits(every_power)
    offsets = np.arange(-300, 301, dtype=np.int64)  # ulps around each power (past both gap changes)
    near = (power_bits[:, None].astype(np.int64) + offsets[None, :]).reshape(-1)
    near = near[(near > 0) & (near < 0x7FF0000000000000)].astype(np.uint64).view(np.float64)
    subnormal_bits = np.concatenate([np.arange(1, n // 2, dtype=np.uint64),
                                     rng.integers(1, 1 << 52, n // 2, dtype=np.uint64)])
    magnitude = 10.0 ** rng.uniform(-6.0, 5.0, 7 * n)  # 1e-6 .. 1e5: mm, deg, N, Nm of a result
    signs = rng.choice([-1.0, 1.0], 7 * n)
    families = [
        ("random bit patterns", rng.integers(0, 2**64, 5 * n, dtype=np.uint64).view(np.float64)),
        ("1e-6 .. 1e5", signs * magnitude),
        ("short decimals", np.round(signs[: 2 * n] * magnitude[: 2 * n] * (scale := 10.0 ** rng.integers(0, 10, 2 * n)))
         / scale),
        ("whole numbers", np.concatenate([rng.integers(-(2**53), 2**53, n // 2).astype(np.float64),
                                          rng.integers(-100000, 100000, n // 2).astype(np.float64)])),
        ("halves, quarters, eighths", rng.integers(-(10**6), 10**6, n) / rng.choice([2.0, 4.0, 8.0], n)),
        ("near powers of two and ten", np.concatenate([near, -near])),
        ("subnormals", np.concatenate([subnormal_bits.view(np.float64), -subnormal_bits.view(np.float64)])),
        ("special", np.array([0.0, -0.0, np.inf, -np.inf, np.nan, -np.nan, 5e-324, -5e-324, 1e-323,
                              2.2250738585072014e-308, 2.225073858507201e-308, 1.7976931348623157e308,
                              -1.7976931348623157e308, 9007199254740992.0, 9007199254740993.0, 1e15, 1e16,
                              1e-4, 1e-5, 0.1, 0.2, 0.3, 1 / 3, 123456789012345680.0, 1e23, 8.41e21,
                              5e-310, 9.999999999999999e22, 0.30000000000000004, 2.0**-1022 * 1.5])),
        ("NaN payloads", np.array([0x7FF0000000000001, 0xFFF8000000000001, 0x7FFFFFFFFFFFFFFF],
                                  dtype=np.uint64).view(np.float64)),
    ]
    return families


def test_number_text_is_python_repr_and_reads_back_bit_for_bit(lib):
    """Ten million doubles (any bit pattern; results' magnitudes; short decimals; whole numbers;
    halves; a few hundred ulps around every power of two and of ten; subnormals; max, min, -0,
    inf, nan): numtext.c's text is Python's repr in the file's layout, byte for byte, and Python's
    float reads it back to the same bits (NaN as a NaN)."""
    rng = np.random.default_rng(20261217)
    counted = 0
    for name, values in _families(rng, ORACLE_VALUES):
        counted += values.size
        for start in range(0, values.size, 1_000_000):
            chunk = values[start : start + 1_000_000]
            got, expected = _c_text(lib, chunk), _python_text(chunk)
            if got != expected:
                lines = got.split("\n")
                wrong = [(v, g, e) for v, g, e in zip(chunk.tolist(), lines, expected.split("\n"), strict=False)
                         if g != e]
                pytest.fail(f"{name}: {len(wrong)} texts differ from repr, e.g. (value, C, repr) {wrong[:5]}")
            back = np.array(list(map(float, got.split("\n")[:-1])))
            same = (_bits(back) == _bits(chunk)) | (np.isnan(back) & np.isnan(chunk))
            assert same.all(), f"{name}: {chunk[~same][:5]} do not read back"
    assert counted >= ORACLE_VALUES


def test_number_text_stays_within_its_bytes(lib):
    """kc_format_double writes at most kc_numtext_max() bytes, even for the longest texts (a sign, 17
    digits, a point and a three-digit exponent; the point after 16 digits; 0.000 and 17 digits):
    the bytes after them are untouched, and the returned length is the text's."""
    size = int(lib.kc_numtext_max())
    lib.kc_format_double.argtypes = [ctypes.c_double, ctypes.c_void_p]
    lib.kc_format_double.restype = ctypes.c_int
    rng = np.random.default_rng(7)
    values = np.concatenate([
        -(1.0 + rng.random(2000)) * 10.0 ** rng.integers(-324, 308, 2000),
        -(1.0 + rng.random(2000)) * 1e15, -(1.0 + rng.random(2000)) * 1e-4,
        [-1.2345678901234567e-308, -5e-324, -1.7976931348623157e308, -1234567890123456.7, -0.00012345678901234567],
    ])
    buffer = ctypes.create_string_buffer(size + 16)
    for value in values.tolist():
        ctypes.memset(buffer, 0xA5, size + 16)
        length = lib.kc_format_double(value, buffer)
        raw = buffer.raw
        assert raw[size:] == b"\xa5" * 16, value
        assert raw[:length].decode() == _python_text(np.array([value]))[:-1]
    assert len(repr(-1.2345678901234567e-308)) + 1 <= size  # the separator fits as well


_LOGS = r"""
#include "%s"
#include <stdio.h>
int main(void) {
    for (int q = -1200; q <= 1200; q++) printf("%%d %%d %%d\n", flog10pow2(q), flog10_three_quarters_pow2(q), flog2pow10(q));
    return 0;
}
"""


def _floor_log10(num: int, den: int) -> int:
    """The largest k with 10^k <= num / den (positive integers), exactly."""
    k = int((num.bit_length() - den.bit_length()) * 0.30103) - 2

    def at_most(k: int) -> bool:  # 10^k <= num / den
        return 10**k * den <= num if k >= 0 else den <= num * 10**-k

    while at_most(k + 1):
        k += 1
    while not at_most(k):
        k -= 1
    return k


def _two(q: int) -> tuple[int, int]:
    return (2**q, 1) if q >= 0 else (1, 2**-q)


def test_fixed_point_logarithms_and_table_are_exact(tmp_path):
    """numtext.c's floor(q log10 2), floor(log10(3/4 2^q)) and floor(q log2 10) for |q| <= 1200 equal
    exact integer computations; each table entry g of 10^e is floor(10^e / 2^r) + 1 with
    2^125 <= g - 1 < 2^126 for the r = floor(e log2 10) - 125 the C code assumes; and
    tools/numtext_table.py --check agrees that the table is its output."""
    if shutil.which("gcc") is None:
        pytest.fail("gcc was not found on PATH")
    source = tmp_path / "logs.c"
    source.write_text(_LOGS % SOURCE, encoding="utf-8")
    program = tmp_path / "logs"
    flags = [f for f in native.CFLAGS if f not in ("-shared", "-fPIC")]
    subprocess.run(["gcc", *flags, "-Wno-unused-function", str(source), "-o", str(program)], check=True)
    rows = subprocess.run([str(program)], capture_output=True, text=True, check=True).stdout.split("\n")
    logs = {q: tuple(map(int, row.split())) for q, row in zip(range(-1200, 1201), rows, strict=False)}
    for q in range(-1200, 1201):
        num, den = _two(q)
        assert logs[q] == (_floor_log10(num, den), _floor_log10(3 * num, 4 * den), _floor_log2_pow10(q)), q
    text = SOURCE.read_text(encoding="utf-8")
    entries = re.findall(r"\{UINT64_C\(0x([0-9a-f]{16})\), UINT64_C\(0x([0-9a-f]{16})\)\}, /\* 10\^(-?\d+) \*/", text)
    assert [int(e) for _, _, e in entries] == list(range(324, -293, -1))
    for g1, g0, e_text in entries:
        e = int(e_text)
        g = (int(g1, 16) << 63) + int(g0, 16)
        assert int(g0, 16) < 2**63
        r = logs[e][2] - 125
        # (g - 1) 2^r <= 10^e < g 2^r, exactly
        ten = (10**e, 1) if e >= 0 else (1, 10**-e)
        two = (2**r, 1) if r >= 0 else (1, 2**-r)
        assert (g - 1) * two[0] * ten[1] <= ten[0] * two[1] < g * two[0] * ten[1], e
        assert 2**125 <= g - 1 < 2**126, e
    check = subprocess.run([sys.executable, str(REPO / "tools" / "numtext_table.py"), "--check"],
                           capture_output=True, text=True)
    assert check.returncode == 0, check.stderr


def _floor_log2_pow10(e: int) -> int:
    """The largest r with 2^r <= 10^e."""
    if e >= 0:
        return (10**e).bit_length() - 1
    d = 10**-e  # 2^r <= 1/d: r = -ceil(log2 d)
    return -((d - 1).bit_length()) if d & (d - 1) else -(d.bit_length() - 1)
