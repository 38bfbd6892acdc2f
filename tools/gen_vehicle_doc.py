#!/usr/bin/env python3
"""Writes docs/vehicle-file.md from kcengine/data/vehicle_schema.csv (the one source of the keys).

Usage: python tools/gen_vehicle_doc.py [--check]   (--check: exit 1 if the committed file is stale)
"""

from __future__ import annotations

import argparse
import csv
import io
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = ROOT / "kcengine" / "data" / "vehicle_schema.csv"
DOC = ROOT / "docs" / "vehicle-file.md"

HEADER = """# Vehicle file reference

A vehicle is plugged into the FMU as data: a JSON file named by the FMU's string parameter
`vehicle_file` (empty: the FMU's built-in `resources/vehicle.json`, a copy of
`vehicles/compact_car.json`). A new vehicle never needs a recompile.

*This page is generated from `kcengine/data/vehicle_schema.csv` by `tools/gen_vehicle_doc.py`; the
FMU's C loader and `kcengine.load_vehicle` are generated from / read the same table.*

## Conventions

- Keys are nested JSON objects; the dotted paths below name them (`front.spring.rate_N_per_mm` is
  `{"front": {"spring": {"rate_N_per_mm": ...}}}`). Every key is required except the force-deflection
  tables (type `curve`) and the keys marked optional (their meaning says what leaving one out means;
  the FMU reads a left-out number as 0); an unknown key is an error (with the nearest valid key
  suggested), so a typo never goes unnoticed.
- Coordinates: ISO 8855 design frame, x forward, y left, z up, origin on the ground plane (the rig's
  pads are at z = 0), vehicle at its design (loaded) position. Hardpoints are given for the **left**
  side (y > 0) and mirrored for the right.
- Units are those in each key's name and in the table (mm, deg, kg, N/mm, N.m/deg); the FMU converts
  to SI on load. Angles follow `shared/kc-reference.md`: toe + = toe-in, camber + = top outward.
- Besides the per-key checks below, the model checks the geometry and names the keys involved:
  coincident points (zero-length tie rod, spring, strut axis, arm pivot axis), a ball joint on its
  arm's pivot axis, a drop link that cannot turn the bar, bump stop length above rebound stop length,
  right-side points where left ones are expected, unsprung masses exceeding the total, and a vehicle
  that cannot settle to static equilibrium.
- Both loaders (the FMU's and `kcengine.load_vehicle`) also refuse, naming the key and the values: a
  wheel centre so low that its tyre would be compressed by more than 3 times its static deflection (the
  corner's share of the weight over the tyre's vertical rate), or a tenth of its unloaded radius where
  that allows more (a stiff tyre), at the design position, and compliant rack
  mounts (a rate or table given) without a radial and a torsional rate or table. A leading UTF-8 byte
  order mark is skipped.

## Force-deflection tables

A bushing axis is linear (its rate key) unless its `..._curve` key gives a table of measured points,
`[[deflection, force], ...]` in the units of the table below (`mm->N`: deflection in mm, force in N;
`deg->N.m`: rotation in deg, moment in N.m), for example

```json
"radial_curve": [[0, 0], [1, 1500], [2, 3200], [3, 5600], [4, 9500]]
```

- 2 to 32 pairs; deflections and forces strictly increasing (a positive rate everywhere, so the
  equilibrium stays unique); the table passes through `[0, 0]` (the design position is unloaded).
- A table whose first point is `[0, 0]` is a half table: the FMU mirrors it (the bushing is the same
  both ways). Give negative deflections as well for an asymmetric bushing.
- The FMU interpolates with a monotone cubic (Fritsch-Butland slopes: smooth, no overshoot) and goes
  on past the last point along the end segment's rate. The rate key of that axis is then not used
  for the restoring force; the damping uses the table's local rate times `damping_time_s`.
- A radial (or conical) table acts on the magnitude of the radial deflection (of the tilt), whatever
  its direction: the force f(r) points back along the deflection, so the bushing stays axisymmetric.
  `kinematic = true` still makes the bushing an ideal joint.

## Keys

| key | type | unit | allowed | meaning |
|---|---|---|---|---|
"""


def rows() -> list[dict[str, str]]:
    text = "".join(line for line in SCHEMA.read_text().splitlines(keepends=True) if not line.startswith("#"))
    return list(csv.DictReader(io.StringIO(text)))


def allowed(row: dict[str, str]) -> str:
    required = row["required"].strip()
    if required.startswith("when "):  # a key of one template or variant: required there, refused elsewhere
        name, _, values = required[len("when "):].partition("=")
        choice = " or ".join(f"`{v.strip()}`" for v in values.split("|"))
        row = {**row, "required": "yes"}
        return f"only when `{name.strip()}` is {choice} (required then); " + allowed(row)
    if row["type"].startswith("enum:"):
        return " or ".join(f"`{v}`" for v in row["type"][5:].split("|"))
    lo, hi = row["min"].strip(), row["max"].strip()
    if row["type"] == "vec3":
        return f"3 numbers, each in [{lo}, {hi}]" if lo or hi else "3 numbers"
    if row["type"] == "string":
        return "text"
    if row["type"] == "curve":
        return "optional; 2 to 32 [deflection, force] pairs"
    optional = "optional; " if row["required"] == "no" else ""
    return optional + (f"[{lo}, {hi}]" if lo or hi else "any finite number")


def render() -> str:
    out = io.StringIO()
    out.write(HEADER)
    for r in rows():
        kind = "enum" if r["type"].startswith("enum:") else r["type"]
        out.write(f"| `{r['key']}` | {kind} | {r['unit']} | {allowed(r)} | {r['description']} |\n")
    return out.getvalue()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--check", action="store_true", help="fail if docs/vehicle-file.md is not up to date")
    args = ap.parse_args(argv)
    text = render()
    if args.check:
        if not DOC.exists() or DOC.read_text() != text:
            print(f"{DOC} is stale: run python tools/gen_vehicle_doc.py", file=sys.stderr)
            return 1
        return 0
    DOC.write_text(text)
    print(f"wrote {DOC}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
