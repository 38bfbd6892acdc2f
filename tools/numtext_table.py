#!/usr/bin/env python3
"""The powers of ten of kcengine/native/numtext.c, computed exactly with Python's integers.

For each e = -K_MAX .. -K_MIN (numtext.c reads entry k - K_MIN for 10^-k), 10^e = beta * 2^r with
2^125 <= beta < 2^126, and the table holds g = floor(beta) + 1 split as g1 * 2^63 + g0 (g0 < 2^63):
the 126-bit upper approximation of 10^e that Schubfach's bounds need (Giulietti, "The Schubfach way
to render doubles", 2020, section 9.8.3).

Usage::

    python tools/numtext_table.py           # rewrite the table between the markers in numtext.c
    python tools/numtext_table.py --check   # exit 1 when numtext.c's table is not what this computes
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SOURCE = ROOT / "kcengine" / "native" / "numtext.c"
K_MIN = -324  # the smallest decimal exponent k of a double's interval (subnormals scaled by 10)
K_MAX = 292
BEGIN = "/* BEGIN numtext_table.py */\n"
END = "/* END numtext_table.py */\n"


def g_of(e: int) -> int:
    """floor(10^e / 2^r) + 1 for the r that puts 10^e / 2^r in [2^125, 2^126)."""
    if e >= 0:
        n, d = 10**e, 1
    else:
        n, d = 1, 10**-e
    # r = floor(log2(10^e)) - 125, found exactly from the bit lengths
    r = n.bit_length() - d.bit_length() - 125
    while True:
        num, den = (n, d << r) if r >= 0 else (n << -r, d)
        beta = num // den
        if beta < 1 << 125:
            r -= 1
        elif beta >= 1 << 126:
            r += 1
        else:
            return beta + 1


def table() -> str:
    """The C text of the table, one line per power."""
    lines = [BEGIN, f"static const uint64_t G[{K_MAX - K_MIN + 1}][2] = {{ /* g1, g0 of 10^-k, k = {K_MIN}.. */\n"]
    for k in range(K_MIN, K_MAX + 1):
        g = g_of(-k)
        g1, g0 = g >> 63, g & ((1 << 63) - 1)
        lines.append(f"    {{UINT64_C(0x{g1:016x}), UINT64_C(0x{g0:016x})}}, /* 10^{-k} */\n")
    lines.append("};\n")
    lines.append(END)
    return "".join(lines)


def current(text: str) -> str:
    """The table block now in numtext.c (markers included)."""
    start, end = text.index(BEGIN), text.index(END) + len(END)
    return text[start:end]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="only compare; exit 1 when they differ")
    args = ap.parse_args(argv)
    text = SOURCE.read_text(encoding="utf-8")
    wanted = table()
    if args.check:
        if current(text) != wanted:
            print(f"{SOURCE}: the powers-of-ten table differs from tools/numtext_table.py's", file=sys.stderr)
            return 1
        return 0
    new = text.replace(current(text), wanted)
    if new != text:
        tmp = SOURCE.with_name(SOURCE.name + ".tmp")
        tmp.write_text(new, encoding="utf-8")
        tmp.replace(SOURCE)
    print(f"{SOURCE}: table of {K_MAX - K_MIN + 1} powers written")
    return 0


if __name__ == "__main__":
    sys.exit(main())
