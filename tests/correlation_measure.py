"""Synthetic measurements for the correlation tests, made by the rig itself (the real FMU): a vehicle
(perhaps perturbed) run through a test as a physical rig would record it, then stripped of what only a
simulation knows (phases, test number, schedule, vehicle data), with noise, sensor offsets, another
sample rate and loop count, and a clock of its own."""

from __future__ import annotations

import copy
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from kcengine import KCResult, KCTest, VirtualKCTestRig

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE_VEHICLE = ROOT / "vehicles" / "compact_car.json"

NOISE = {"mm": 0.02, "deg": 0.003, "N": 3.0, "N.m": 0.3}
"""Standard deviation of the measurement noise per unit (a rig's transducers at their best)."""


def vehicle_file(folder: Path, name: str, change: Callable[[dict[str, Any]], None] | None = None) -> Path:
    """The example vehicle, changed by ``change`` (editing the parsed JSON), written to ``folder/name.json``."""
    data = json.loads(EXAMPLE_VEHICLE.read_text(encoding="utf-8"))
    data = copy.deepcopy(data)
    if change is not None:
        change(data)
    path = folder / f"{name}.json"
    path.write_text(json.dumps(data, indent=1), encoding="utf-8")
    return path


@dataclass(frozen=True)
class Measured:
    """A synthetic measurement and what made it: ``shift`` = its time - the simulation's, at the sweep start."""

    result: KCResult
    shift: float
    raw: KCResult


def measure(
    rig: VirtualKCTestRig,
    test: KCTest,
    simulated: KCResult,
    *,
    cycles: int = 2,
    samples_per_loop: int = 1024,
    hold_time: float = 1.5,
    clock_start: float = 4.2,
    noise: float = 1.0,
    toe_offset_deg: float = 0.0,
    setup_z_offset_mm: float = 0.0,
    seed: int = 0,
) -> Measured:
    """Run ``test`` on ``rig`` as a physical rig would record it and strip it to channels and set-up offsets.

    Another loop count (``cycles``), sampling per loop (``samples_per_loop``, 0: the test's rate), a
    longer hold before the sweep (``hold_time``) and a clock that reads ``clock_start`` at the run's start
    shift the sweep; Gaussian noise of ``noise`` times :data:`NOISE` on every continuous channel; toe
    read ``toe_offset_deg`` high (a sensor zero); the set-up wheel-centre heights ``setup_z_offset_mm``
    high (the rig's own reference).
    """
    changes: dict[str, Any] = {"cycles": cycles, "hold_time": hold_time}
    if samples_per_loop:
        changes["samples_per_loop"] = samples_per_loop
    raw = rig.run(test.replace(**changes))
    rng = np.random.default_rng(seed)
    data = np.array(raw.data)
    for j, ch in enumerate(raw.channels):
        if ch.kind == "continuous":
            data[:, j] += rng.normal(0.0, noise * NOISE.get(ch.unit, 0.0), size=len(raw))
        if ch.name.endswith(" toe"):
            data[:, j] += toe_offset_deg
    offsets = dict(raw.setup_offsets)
    for name in list(offsets):
        if name.endswith("wheel centre z"):
            offsets[name] += setup_z_offset_mm
    measured = KCResult(raw.time + clock_start, data, raw.channels, offsets, vehicle_name="measured on the rig")
    shift = clock_start + raw.phases[test.phase][0] - simulated.phases[test.phase][0]
    return Measured(measured, shift, raw)


def write_spmm(made: Measured, folder: Path, stem: str = "bounce_spmm") -> dict[str, Path]:
    """``made`` (kcrig channels) as a physical rig's files under the SPMM map's names: a CSV with a
    names and a units row (values in kcrig's units, the map's sign and offset undone), a MATLAB file
    (values in the map's units, which the file does not carry) and an MDF4 file (units with each
    channel, its time the master channel)."""
    import scipy.io

    from kcengine.correlation import conversion, spmm_channel_map

    result = made.result
    have = {ch.name for ch in result.channels}
    names, units, columns, mat = ["Time"], ["s"], [result.time], {"Time": result.time}
    for entry in spmm_channel_map():
        if entry.role != "channel" or entry.channel.name not in have:
            continue
        value = result.get_channel(entry.channel.name) / entry.sign  # kcrig = sign * (measured - offset)
        names.append(entry.measured_name)
        units.append(entry.channel.unit)
        columns.append(value + entry.offset)
        if entry.measured_unit:
            scale, shift = conversion(entry.channel.unit, entry.measured_unit)
            mat[entry.measured_name] = value * scale + shift + entry.offset
    csv = folder / f"{stem}.csv"
    with csv.open("w", encoding="utf-8") as f:
        f.write(",".join(names) + "\n" + ",".join(units) + "\n")
        np.savetxt(f, np.column_stack(columns), delimiter=",", fmt="%.7g")  # as a rig's export: 7 digits
    mat_path = folder / f"{stem}.mat"
    scipy.io.savemat(mat_path, mat)
    from asammdf import MDF, Signal

    mdf = MDF(version="4.10")
    mdf.append([Signal(np.asarray(c, dtype=float), result.time, name=n, unit=u)
                for n, u, c in zip(names[1:], units[1:], columns[1:], strict=True)])
    mf4 = folder / f"{stem}.mf4"
    mdf.save(mf4, overwrite=True)
    mdf.close()
    return {"csv": csv, "mat": mat_path, "mf4": mf4}
