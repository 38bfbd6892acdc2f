"""A thin FMPy driver for the physics tests: the real FMU, stepped by hand.

The physics tests talk to the FMU through FMPy directly (not through kcengine), so that a
fault in the engine cannot hide or fake a fault in the model.
"""

from __future__ import annotations

import contextlib
import shutil
import tempfile
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2StepFinishedTYPE,
)

ROOT = Path(__file__).resolve().parents[1]
FMU_PATH = ROOT / "fmu" / "build" / "VirtualKCRig.fmu"
VEHICLE = ROOT / "vehicles" / "compact_car.json"
CORNERS = ("FL", "FR", "RL", "RR")


def logging_callbacks(messages: list[str], statuses: list[int] | None = None) -> fmi2CallbackFunctions:
    """FMI callbacks whose logger appends each message (as the FMU passed it) to ``messages`` and, when
    given, its FMI status to ``statuses``."""

    def logger(env, name, status, category, message):
        messages.append(message.decode(errors="replace"))
        if statuses is not None:
            statuses.append(status)

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    callbacks.stepFinished = fmi2StepFinishedTYPE()
    return callbacks


class FmuRun:
    """One instantiated FMU, initialised (settled) and ready to step."""

    def __init__(
        self,
        vehicle_file: str | Path | None = None,
        parameters: Mapping[str, float | int] | None = None,
        inputs: Mapping[str, float | int | bool] | None = None,
        fmu_path: Path = FMU_PATH,
        log: list[str] | None = None,
        unzip_dir: str | Path | None = None,
    ) -> None:
        """``unzip_dir``: an FMU already extracted there (kept on close), so that several instances
        share one loaded library; by default each instance extracts its own copy."""
        self.md = read_model_description(str(fmu_path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self._owns_dir = unzip_dir is None
        self._dir = extract(str(fmu_path)) if unzip_dir is None else str(unzip_dir)
        self.log = log if log is not None else []
        self.log_status: list[int] = []  # the FMI status of each message in self.log
        callbacks = logging_callbacks(self.log, self.log_status)
        self._callbacks = callbacks
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self._dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName="physics",
        )
        self.fmu.instantiate(callbacks=callbacks, loggingOn=True)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        if vehicle_file is not None:
            self.set("vehicle_file", str(vehicle_file))
        for k, v in (parameters or {}).items():
            self.set(k, v)
        for k, v in (inputs or {}).items():
            self.set(k, v)
        self.fmu.exitInitializationMode()
        self.time = 0.0
        self.step_count = 0
        self.h = 0.01

    def close(self) -> None:
        try:
            with contextlib.suppress(FMICallException):  # an instance in the error state only frees (FMI 2.0)
                self.fmu.terminate()
            self.fmu.freeInstance()
        finally:
            if self._owns_dir:
                shutil.rmtree(self._dir, ignore_errors=True)

    def __enter__(self) -> FmuRun:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def set(self, name: str, value: float | bool | str) -> None:
        v = self.vars[name]
        vr = [v.valueReference]
        if v.type == "Real":
            self.fmu.setReal(vr, [float(value)])
        elif v.type == "Integer":
            self.fmu.setInteger(vr, [int(value)])
        elif v.type == "Boolean":
            self.fmu.setBoolean(vr, [bool(value)])
        else:
            self.fmu.setString(vr, [str(value)])

    def get(self, name: str) -> float:
        v = self.vars[name]
        vr = [v.valueReference]
        if v.type == "Real":
            return self.fmu.getReal(vr)[0]
        if v.type == "Integer":
            return self.fmu.getInteger(vr)[0]
        if v.type == "Boolean":
            return self.fmu.getBoolean(vr)[0]
        return self.fmu.getString(vr)[0]

    def get_many(self, names: Iterable[str]) -> dict[str, float]:
        return {n: self.get(n) for n in names}

    def step(self, **inputs: float | bool) -> None:
        """Sets inputs (values for the end of the step) and advances one communication step."""
        for k, v in inputs.items():
            self.set(k, v)
        self.fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=self.h)
        self.step_count += 1
        self.time = self.step_count * self.h

    def setup(self) -> None:
        """Set-up: settle (done at initialisation), lock axes and references, hold the table."""
        self.step(coord_system_set=True, table_z_mode=1, table_roll_mode=1, table_pitch_mode=1)

    def sweep(self, name: str, values: Iterable[float], outputs: Iterable[str]) -> dict[str, np.ndarray]:
        """Steps through values of one input, recording outputs after each step."""
        outs = list(outputs)
        rec: dict[str, list[float]] = {o: [] for o in outs}
        for val in values:
            self.step(**{name: val})
            for o in outs:
                rec[o].append(self.get(o))
        return {k: np.asarray(v) for k, v in rec.items()}


def corner_names(quantity: str) -> list[str]:
    return [f"{c}.{quantity}" for c in CORNERS]


def temp_vehicle(modify: Mapping[str, object] | None = None, drop: Iterable[str] = (), base: Path = VEHICLE) -> Path:
    """A copy of the example vehicle (or of `base`) with dotted keys replaced or removed, in a temp dir."""
    import json

    data = json.loads(base.read_text())
    for key, value in (modify or {}).items():
        node = data
        parts = key.split(".")
        for p in parts[:-1]:
            node = node[p]
        node[parts[-1]] = value
    for key in drop:
        node = data
        parts = key.split(".")
        for p in parts[:-1]:
            node = node[p]
        del node[parts[-1]]
    d = Path(tempfile.mkdtemp(prefix="kcrig_vehicle_"))
    p = d / "vehicle.json"
    p.write_text(json.dumps(data, indent=1))
    return p


def ideal_front() -> dict[str, float]:
    """Vehicle-file changes that make every front connection ideal: the LCA and bar bushings, the top
    mount, the rack mounts and the tie rods (for temp_vehicle)."""
    mod = {"front.steering.tie_rod_rate_N_per_mm": 0.0, "front.bushings.top_mount_radial_N_per_mm": 0.0,
           "front.bushings.top_mount_axial_N_per_mm": 0.0, "front.bushings.top_mount_conical_Nm_per_deg": 0.0,
           "front.bushings.rack_mounts.radial_N_per_mm": 0.0, "front.bushings.rack_mounts.torsional_Nm_per_deg": 0.0,
           "front.bushings.rack_mounts.conical_Nm_per_deg": 0.0}
    for b in ("lca_front", "lca_rear", "arb"):
        for r in ("radial_N_per_mm", "axial_N_per_mm", "torsional_Nm_per_deg", "conical_Nm_per_deg"):
            mod[f"front.bushings.{b}.{r}"] = 0.0
    return mod


def kinematic_table_sweep(vehicle_file: Path, name: str, values: np.ndarray, outputs: Iterable[str],
                          corners: Iterable[str] = ("RL", "RR")) -> dict[str, np.ndarray]:
    """A table sweep (``name``: ``table_z``, ``table_roll``, ...) of the kinematic car held at set-up: the
    ``corners``' ``outputs`` (``"<corner>.<output>"``), and their wheel centres also in the body's (design)
    frame, ``<corner>.design_wc_*`` (the vehicle axes are locked to the body at set-up)."""
    corners = list(corners)
    names = [f"{c}.{q}" for c in corners for q in outputs]
    with FmuRun(vehicle_file=vehicle_file, parameters={"kinematic": True, "solver_tolerance": 1e-10},
                inputs={"table_z_mode": 1, "table_roll_mode": 1, "table_pitch_mode": 1}) as run:
        run.setup()
        base = {f"{c}.{q}": run.get(f"{c}.{q}_setup") for c in corners for q in ("wc_x", "wc_y", "wc_z")}
        origin = {"wc_x": run.get("setup.origin_x"), "wc_y": run.get("setup.origin_y"), "wc_z": 0.0}
        rec = run.sweep(name, values, names)
    for c in corners:
        for q in ("wc_x", "wc_y", "wc_z"):
            rec[f"{c}.design_{q}"] = rec[f"{c}.{q}"] + base[f"{c}.{q}"] + origin[q]
    return rec
