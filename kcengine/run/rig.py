"""The virtual K&C test rig: runs schedules on the VirtualKCRig FMU and returns KCResult objects.

The FMU is extracted and instantiated once per :class:`VirtualKCTestRig`; each :meth:`run` resets
the instance (``fmi2Reset``), sets the parameters (``vehicle_file``), initialises and steps through
the schedule at its sample rate.

Alignment (the model is quasi-static: ``fmi2DoStep(t_k, h)`` computes the equilibrium at
``t_k + h`` with the inputs set before the call):

- sample 0 is read after ``fmi2ExitInitializationMode`` with the inputs at ``t_0`` set during
  initialisation;
- before ``fmi2DoStep(t_k, h)`` the inputs are set to their values at ``t_{k+1}``, and sample
  ``k+1`` is read after it, so each output sample comes from the inputs at the same time;
- Integer/Boolean events take effect at the first sample time at or after the event time (they
  are written only when their value changes).
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import hashlib
import json
import math
import os
import shutil
from collections import OrderedDict
from collections.abc import Callable, Hashable, Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple, Self, TypeVar

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from .. import native
from ..channels import CHANNELS, Channel
from ..errors import FmuError, KcrigError, ScheduleError, VehicleFileError
from ..fmi_io import (
    FmuLog,
    StringBlock,
    ValueBlock,
    check_status,
    fmi_call,
    make_callbacks,
    raw_function,
)
from ..paths import file_sha256
from ..plan.schedule import Schedule
from ..plan.standard import setup_schedule
from ..plan.testplan import TestPlan, plan_sequence, plan_test
from ..results.result import KCResult
from ..spec.kctest import KCTest, SetupValues
from ..spec.layout import CORNERS
from ..variables import (
    Variable,
    VariableCatalog,
    catalog_from_model_description,
    default_fmu_path,
)
from ..vehicle import Vehicle, load_vehicle

__all__ = ["MODEL_IDENTIFIER", "VirtualKCTestRig", "measured_setup_values", "run_sequence", "run_test"]

MODEL_IDENTIFIER = "VirtualKCRig"

_NATIVE_CHUNK = 1024
"""Steps per call of the C loop: Python gets control back this often (to see Ctrl-C, for one)."""

_PYTHON_PROGRESS_STEPS = 256
"""Steps of the Python loop between progress reports."""

_PLANS_KEPT = 64
"""Test plans a rig keeps (by test; small objects): a test run again is not planned and checked again."""

_SCHEDULES_KEPT = 2
"""Schedules whose input tables a rig keeps (~4 MB each for 60 s at 100 Hz), the ones run last: a
schedule run again, as in a tuning loop or a benchmark, does not build its tables again. Few, as a
suite runs each test once: 4 kept cost ~20 MB of a serial MDF4 suite's peak (197 -> 218 MB)."""

ProgressCallback = Callable[[float, float], None]
"""Called during a run with (simulated time done, total simulated time), both in s from the start."""

_CALL_NAMES = {
    native.CALL_SET_REAL: "fmi2SetReal",
    native.CALL_SET_INTEGER: "fmi2SetInteger",
    native.CALL_SET_BOOLEAN: "fmi2SetBoolean",
    native.CALL_DO_STEP: "fmi2DoStep",
}


def _to_path(value: str | os.PathLike[str]) -> Path:
    return Path(value).expanduser()


_V = TypeVar("_V")


def _kept(cache: OrderedDict[Any, _V], key: Hashable, make: Callable[[], _V], size: int) -> _V:
    """``cache[key]``, made by ``make()`` when missing; the ``size`` used last are kept."""
    value = cache.pop(key, None)
    if value is None:
        value = make()
    cache[key] = value
    while len(cache) > size:
        cache.popitem(last=False)
    return value


class _Inputs(NamedTuple):
    """A schedule's input tables as this rig's FMU takes them (built and checked once per schedule;
    read-only, shared by its runs)."""

    schedule: Schedule  # kept, so that the id the tables are cached under stays its own
    times: np.ndarray
    real: np.ndarray
    int: np.ndarray
    bool: np.ndarray
    int_changes: np.ndarray
    bool_changes: np.ndarray
    k_setup: int
    setup_key: tuple
    coord_lock: int | None  # the first sample with coord_system_set true (None: none)


_GEOMETRY_PARAMETER = "geometry_outputs"
"""The FMU parameter that switches the geometry outputs (the on-request channels) on."""


class _IOPlan(NamedTuple):
    """What a run records for a set of channels: the variables per type (in output-table column order),
    where each lands, and the result's gather (scales and runs of adjacent columns)."""

    channels: tuple[Channel, ...]
    recorded: dict[str, list[Variable]]
    output_index: dict[str, tuple[str, int]]
    gather: tuple[np.ndarray, tuple[tuple[str, int, int, int], ...]]


class VirtualKCTestRig:
    """A virtual K&C rig around one instance of the VirtualKCRig FMU.

    Args:
        fmu_path: the FMU file; default ``$KCRIG_FMU`` or ``fmu/build/VirtualKCRig.fmu`` in the
            checkout kcengine lives in.
        vehicle: a vehicle file (checked with :func:`load_vehicle` here, passed to the FMU as the
            ``vehicle_file`` parameter), a loaded :class:`Vehicle`, or None for the FMU's built-in
            ``resources/vehicle.json``.
        logging: turn on the FMU's debug logging and forward every FMU log line to the
            ``kcengine.fmu`` Python logger (warnings and errors are always forwarded and kept).
        parameters: other parameter values by FMU variable name (SI), e.g. ``{"solver_tolerance": 1e-6}``.
        max_substeps: when the FMU discards a step (``fmi2Discard``, e.g. no convergence), retry it
            in up to this many smaller steps with interpolated inputs (0 or 1: no retry, fail).
        geometry: record the geometry channels too (the on-request group of the channel table: each
            rigid body's pose, for :mod:`kcengine.view`) in every run that does not say otherwise
            (``run(..., geometry=...)``). Off, a run records exactly the other channels and the FMU
            does none of the extra work.

    Use as a context manager (or call :meth:`close`) to free the instance and the extracted files.
    """

    native_loop = True
    """Step in the C loop of :mod:`kcengine.native` when it can be used (same results, a fraction of
    the cost per step); set False on an instance to force the Python loop."""

    def __init__(
        self,
        fmu_path: str | os.PathLike[str] | None = None,
        vehicle: str | os.PathLike[str] | Vehicle | None = None,
        logging: bool = False,
        parameters: Mapping[str, float | int] | None = None,
        max_substeps: int = 16,
        geometry: bool = False,
    ) -> None:
        self._fmu: FMU2Slave | None = None
        self._unzipdir: str | None = None
        self._callbacks: Any = None
        self._instantiated = False
        self._needs_reset = False  # a run has used the instance since it was instantiated or reset
        self._stepping = False  # between fmi2ExitInitializationMode and fmi2Terminate
        self.logging = bool(logging)
        self.log = FmuLog(forward=self.logging)
        self.max_substeps = int(max_substeps)
        self._discarded_steps = 0
        self._substeps = 0
        self._progress: ProgressCallback | None = None

        self.fmu_path = _to_path(fmu_path) if fmu_path is not None else default_fmu_path()
        if not self.fmu_path.is_file():
            hint = (
                "build it with '.venv/bin/python fmu/build.py', or pass fmu_path / set KCRIG_FMU"
                if fmu_path is None
                else "check the path"
            )
            raise FmuError("open FMU", detail=f"FMU file {self.fmu_path} not found; {hint}")
        try:
            self.model_description = read_model_description(str(self.fmu_path))
        except Exception as exc:  # fmpy raises plain Exception / lxml / zipfile errors
            raise FmuError("read modelDescription.xml", detail=f"{self.fmu_path}: {exc}") from exc
        md = self.model_description
        if md.fmiVersion != "2.0" or md.coSimulation is None:
            raise FmuError(
                "open FMU",
                detail=f"{self.fmu_path}: expected an FMI 2.0 co-simulation FMU, got FMI {md.fmiVersion}"
                + ("" if md.coSimulation is not None else " without co-simulation"),
            )
        self.catalog: VariableCatalog = catalog_from_model_description(md, source=str(self.fmu_path))

        self.vehicle = vehicle
        self.parameters = self._check_parameters(parameters or {})
        self.geometry = bool(geometry)
        self._setup_cache: dict[tuple, tuple] = {}
        self._setup_reused = False
        self._plans: OrderedDict[KCTest, TestPlan] = OrderedDict()
        self._built: OrderedDict[tuple, tuple[TestPlan, Schedule]] = OrderedDict()
        self._inputs: OrderedDict[int, _Inputs] = OrderedDict()
        self._scratch: dict[str, np.ndarray] = {}

        self._plan_io()
        if self.geometry:
            self._geometry_plan(True)  # an FMU without the geometry outputs fails here, not at the first run
        try:
            self._unzipdir = extract(str(self.fmu_path))
            self._builtin_vehicle = self._read_builtin_vehicle()
            self._fmu_digest = file_sha256(self.fmu_path)
            self._instantiate()
        except BaseException:
            self.close()
            raise

    # ------------------------------------------------------------------ the vehicle
    @property
    def vehicle(self) -> Vehicle | None:
        """The vehicle the next run uses (None: the FMU's built-in ``resources/vehicle.json``). Assign a
        :class:`Vehicle`, a vehicle file (loaded and checked) or None. Each run reads the file again,
        so an edit in place takes effect at the next run."""
        return self._vehicle

    @vehicle.setter
    def vehicle(self, value: str | os.PathLike[str] | Vehicle | None) -> None:
        self._vehicle = value if isinstance(value, Vehicle) or value is None else load_vehicle(value)

    @property
    def vehicle_name(self) -> str:
        """The name of the vehicle the next run uses (from its file as loaded; a run's result carries
        the name in the file at run time)."""
        if self._vehicle is not None:
            return self._vehicle.name
        return _json_name(getattr(self, "_builtin_vehicle", b""))

    def _read_builtin_vehicle(self) -> bytes:
        try:
            return Path(self._unzipdir or "", "resources", "vehicle.json").read_bytes()
        except OSError:
            return b""

    def _vehicle_snapshot(self) -> tuple[bytes, str]:
        """The vehicle data the FMU will read in this run (file content) and the path it is given."""
        if self._vehicle is None:
            return self._builtin_vehicle, ""
        path = Path(self._vehicle.path)
        try:
            return path.read_bytes(), str(path)
        except OSError as exc:
            raise VehicleFileError(str(path), None, "a readable vehicle file at run time", str(exc)) from None

    # ------------------------------------------------------------------ properties
    @property
    def fmu_version(self) -> str:
        """The model version declared in the FMU's modelDescription.xml ('' if none)."""
        return self.model_description.version or ""

    @property
    def fmi_version(self) -> str:
        """The FMI version of the model description (``"2.0"``)."""
        return self.model_description.fmiVersion

    @property
    def guid(self) -> str:
        return self.model_description.guid

    @property
    def channels(self) -> tuple[Channel, ...]:
        """The channels this rig records (the table's channels whose FMU variable exists; the on-request
        geometry channels only when :attr:`geometry` is on)."""
        return self._geometry_plan(self.geometry).channels

    # ------------------------------------------------------------------ set-up of the I/O blocks
    def _check_parameters(self, parameters: Mapping[str, float | int]) -> dict[str, float | int]:
        out: dict[str, float | int] = {}
        for name, value in parameters.items():
            if name == _GEOMETRY_PARAMETER:
                raise ScheduleError(name, "geometry=True of VirtualKCTestRig or of run() (the rig records the "
                                    "geometry channels then)", "a parameter value")
            var = self.catalog.get(name)
            if var is None or var.causality != "parameter" or var.type not in ("Real", "Integer", "Boolean"):
                names = [v.name for v in self.catalog.select("parameter") if v.type in ("Real", "Integer", "Boolean")]
                raise ScheduleError(
                    name,
                    f"a Real, Integer or Boolean parameter of the FMU (one of: {', '.join(names)})",
                    "unknown name" if var is None else f"a {var.causality} {var.type}",
                )
            if var.type == "Boolean":
                if not isinstance(value, bool):
                    raise ScheduleError(name, "True or False", repr(value))
                out[name] = value
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ScheduleError(name, "a finite number", repr(value))
            lo = -math.inf if var.min is None else var.min
            hi = math.inf if var.max is None else var.max
            if not lo <= value <= hi:
                raise ScheduleError(
                    name, f"a value within [{lo:g}, {hi:g}] {var.unit}".rstrip(), f"{value:g}"
                )
            out[name] = int(value) if var.type == "Integer" else float(value)
        return out

    def _plan_io(self) -> None:
        cat = self.catalog
        self._real_inputs = cat.select("input", "Real")
        self._int_inputs = cat.select("input", "Integer")
        self._bool_inputs = cat.select("input", "Boolean")
        # the input names and start values the schedule's tables are built from, once per FMU
        self._input_defaults = {
            "Real": ([v.name for v in self._real_inputs], [_start(v) for v in self._real_inputs]),
            "Integer": ([v.name for v in self._int_inputs], [int(_start(v)) for v in self._int_inputs]),
            "Boolean": ([v.name for v in self._bool_inputs], [int(_start(v)) for v in self._bool_inputs]),
        }
        vf = cat.get("vehicle_file")
        self._vehicle_var: Variable | None = vf if vf is not None and vf.type == "String" else None

        geo = cat.get(_GEOMETRY_PARAMETER)
        self._geometry_var = geo if geo is not None and geo.causality == "parameter" and geo.type == "Boolean" else None
        described = CHANNELS.described_by(cat)
        self._io_plans = {
            geometry: self._io_plan(tuple(ch for ch in described.recorded(geometry) if ch.fmu_variable in cat))
            for geometry in (False, True)
        }
        self._missing_channels = tuple(ch for ch in CHANNELS if ch.fmu_variable not in cat)
        self._select_io(False)

    def _geometry_plan(self, geometry: bool) -> _IOPlan:
        """The I/O plan of a run with or without the geometry channels; FmuError when the FMU has no
        geometry outputs to record."""
        if geometry and self._geometry_var is None:
            raise FmuError("open FMU", detail=f"{self.fmu_path}: geometry=True, but the FMU has no Boolean parameter "
                           f"{_GEOMETRY_PARAMETER!r} (built before the geometry outputs): rebuild it")
        return self._io_plans[geometry]

    def _select_io(self, geometry: bool) -> None:
        """Make the plan with or without the geometry channels the one the next run reads its outputs by."""
        plan = self._geometry_plan(geometry)
        self._channels, self._recorded, self._output_index, self._gather = (
            plan.channels, plan.recorded, plan.output_index, plan.gather)
        blocks = getattr(self, "_out_blocks", None)
        if blocks is not None:
            self._out = blocks[geometry]
        self._run_geometry = geometry

    def _io_plan(self, channels: tuple[Channel, ...]) -> _IOPlan:
        """Which variables a run records for ``channels``, and how its result gathers them."""
        cat = self.catalog
        # the channels' variables first, in channel order, then the set-up variables not among them:
        # each output table then holds its channels as a few runs of adjacent columns (see _gather)
        recorded: list[str] = []
        for name in [ch.fmu_variable for ch in channels] + [ch.setup_variable for ch in channels]:
            if name and name in cat and name not in recorded:
                recorded.append(name)
        recorded_by_type = {
            t: [cat[n] for n in recorded if cat[n].type == t] for t in ("Real", "Integer", "Boolean")
        }
        for name in recorded:
            if cat[name].type not in ("Real", "Integer", "Boolean"):
                raise FmuError(
                    "open FMU", detail=f"channel variable {name!r} has unsupported type {cat[name].type}"
                )
        # Where each recorded variable lands in the output tables, and the channels as one gather
        # and scale per table (not a strided column copy per channel in every run).
        output_index = {
            var.name: (t, j) for t, variables in recorded_by_type.items() for j, var in enumerate(variables)
        }
        # Runs of channels that are adjacent columns of one output table, in order: the result is
        # one slice multiply per run (a strided column copy per channel, or a fancy-index gather,
        # cost several times as much).
        scales = np.array([ch.scale for ch in channels], dtype=np.float64)
        runs: list[tuple[str, int, int, int]] = []  # (table, first channel, first column, count)
        for k, ch in enumerate(channels):
            t, j = output_index[ch.fmu_variable]
            if runs and runs[-1][0] == t and runs[-1][1] + runs[-1][3] == k and runs[-1][2] + runs[-1][3] == j:
                runs[-1] = (t, runs[-1][1], runs[-1][2], runs[-1][3] + 1)
            else:
                runs.append((t, k, j, 1))
        return _IOPlan(channels, recorded_by_type, output_index, (scales, tuple(runs)))

    def _instantiate(self) -> None:
        md = self.model_description
        self._fmu = FMU2Slave(
            guid=md.guid,
            unzipDirectory=self._unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="kcrig",
        )
        self._callbacks = make_callbacks(self.log)
        mark = self.log.mark()
        try:
            self._fmu.instantiate(callbacks=self._callbacks, loggingOn=self.logging)
        except Exception as exc:  # noqa: BLE001 -- FMPy raises a bare Exception when fmi2Instantiate fails
            raise FmuError("fmi2Instantiate", 3, None, self.log.since(mark), str(exc)) from None
        self._instantiated = True
        self._needs_reset = False
        fmu = self._fmu
        self._in_real = ValueBlock(fmu, "Real", [v.value_reference for v in self._real_inputs])
        self._in_int = ValueBlock(fmu, "Integer", [v.value_reference for v in self._int_inputs])
        self._in_bool = ValueBlock(fmu, "Boolean", [v.value_reference for v in self._bool_inputs])
        self._out_blocks = {
            geometry: {t: ValueBlock(fmu, t, [v.value_reference for v in vs]) for t, vs in plan.recorded.items()}
            for geometry, plan in self._io_plans.items()
        }
        self._out = self._out_blocks[self._run_geometry]
        geo = self._geometry_var
        self._par_geometry = ValueBlock(fmu, "Boolean", [geo.value_reference] if geo is not None else [])
        params = [self.catalog[n] for n in self.parameters]
        self._par_real = ValueBlock(fmu, "Real", [v.value_reference for v in params if v.type == "Real"])
        self._par_real.values[:] = [self.parameters[v.name] for v in params if v.type == "Real"]
        self._par_int = ValueBlock(fmu, "Integer", [v.value_reference for v in params if v.type == "Integer"])
        self._par_int.values[:] = [self.parameters[v.name] for v in params if v.type == "Integer"]
        self._par_bool = ValueBlock(fmu, "Boolean", [v.value_reference for v in params if v.type == "Boolean"])
        self._par_bool.values[:] = [int(self.parameters[v.name]) for v in params if v.type == "Boolean"]
        self._par_str = StringBlock(fmu, [self._vehicle_var.value_reference] if self._vehicle_var else [])

    def _free_instance(self) -> None:
        self._clear_setup_cache()  # saved states belong to the instance
        fmu, self._fmu = self._fmu, None
        if fmu is not None:
            with contextlib.suppress(Exception):
                if self._instantiated:
                    fmu.fmi2FreeInstance(fmu.component)
            with contextlib.suppress(Exception):
                fmu.freeLibrary()
        self._instantiated = False
        self._callbacks = None

    # ------------------------------------------------------------------ life cycle
    def close(self) -> None:
        """Free the FMU instance, unload the library and delete the extracted files (idempotent)."""
        try:
            if self._fmu is not None and self._instantiated and self._stepping:
                with contextlib.suppress(Exception):
                    self._fmu.terminate()
        finally:
            self._stepping = False
            self._free_instance()
            if self._unzipdir is not None:
                shutil.rmtree(self._unzipdir, ignore_errors=True)
                self._unzipdir = None

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        with contextlib.suppress(Exception):
            self.close()

    def __repr__(self) -> str:
        state = "open" if self._fmu is not None else "closed"
        return f"VirtualKCTestRig({str(self.fmu_path)!r}, vehicle {self.vehicle_name!r}, {state})"

    # ------------------------------------------------------------------ running
    def settle(self, sample_rate: float = 100.0, duration_s: float | None = None) -> KCResult:
        """Run the set-up only (see :func:`kcengine.plan.standard.setup_schedule`)."""
        return self.run(setup_schedule(sample_rate, duration_s))

    def run(
        self,
        schedule: Schedule | KCTest,
        record_inputs: bool = False,
        progress: ProgressCallback | None = None,
        geometry: bool | None = None,
    ) -> KCResult:
        """Run ``schedule`` (or a test read from the workbook with ``CreateKCTest``) from a freshly
        reset FMU and return the recorded channels.

        ``record_inputs=True`` also reads back every input from the FMU after each step into
        ``result.inputs`` (SI), to check what the model was given. ``progress`` is called now and then
        with (simulated time done, total), in s from the start (e.g. :meth:`kcengine.progress.ProgressLine.update`).
        ``geometry`` records the on-request geometry channels too (None: the rig's :attr:`geometry`).
        """
        if isinstance(schedule, KCTest):
            test = schedule
            plan = _kept(self._plans, test, lambda: plan_test(test, self.catalog), _PLANS_KEPT)
            return self.run_plan(plan, record_inputs, progress, geometry)
        if not isinstance(schedule, Schedule):
            raise ScheduleError("schedule", "a kcengine.Schedule or KCTest", type(schedule).__name__)
        return self._run(schedule, record_inputs, progress, geometry)

    def run_plan(
        self,
        plan: TestPlan,
        record_inputs: bool = False,
        progress: ProgressCallback | None = None,
        geometry: bool | None = None,
    ) -> KCResult:
        """Run a test plan (:mod:`kcengine.plan.testplan`): when its amplitudes refer to set-up values,
        run its set-up alone and measure them (:func:`measured_setup_values`); then build the whole
        schedule with them and run it (it starts with the same set-up, since every run starts from
        reset, and the static loads of both must agree).

        The result's metadata gains the plan's (``test_no`` and ``test_name``, or ``sequence``; the
        ``defaults_used`` of blank workbook cells) and ``setup_values`` (what the amplitudes were
        resolved with: static loads in N, wheel-centre positions in m). ``geometry`` as in :meth:`run`.
        """
        # The measuring run records as the test's run will, so that run finds its set-up state saved.
        setup = (measured_setup_values(self._run(plan.setup, record_inputs, None, geometry))
                 if plan.setup is not None else None)
        schedule = self._schedule_of(plan, setup)
        result = self._run(schedule, record_inputs, progress, geometry)
        if setup is not None:
            measured = measured_setup_values(result).fz
            for c in CORNERS:
                if not math.isclose(measured[c], setup.fz[c], rel_tol=1e-9, abs_tol=1e-6):
                    raise KcrigError(
                        f"{schedule.name}: the set-up of the run gave a static load at {c} of "
                        f"{measured[c]:.6g} N, the set-up run {setup.fz[c]:.6g} N; the amplitudes were "
                        "resolved with the latter"
                    )
        result.metadata.update(plan.metadata)
        if setup is not None:
            result.metadata["setup_values"] = {
                "fz": dict(setup.fz),
                "wc_x": dict(setup.wc_x or {}),
                "wc_y": dict(setup.wc_y or {}),
            }
        return result

    def _schedule_of(self, plan: TestPlan, setup: SetupValues | None) -> Schedule:
        """``plan.build(setup)``, built once for the plan and set-up values (the plan is kept with it, so
        that its id stays its own)."""
        values = None if setup is None else tuple(
            tuple(sorted(part.items())) if part is not None else None for part in (setup.fz, setup.wc_x, setup.wc_y)
        )
        entry = _kept(self._built, (id(plan), values), lambda: (plan, plan.build(setup)), _SCHEDULES_KEPT)
        return entry[1]

    def _inputs_of(self, schedule: Schedule) -> _Inputs:
        """The input tables of ``schedule`` for this FMU, checked against its variables (once)."""

        def make() -> _Inputs:
            schedule.validate(self.catalog)
            n = schedule.n_steps
            real_in = np.ascontiguousarray(schedule.real_values(*self._input_defaults["Real"]))
            int_in = np.ascontiguousarray(schedule.discrete_values(*self._input_defaults["Integer"]))
            bool_in = np.ascontiguousarray(schedule.discrete_values(*self._input_defaults["Boolean"]))
            int_changes = np.zeros(n + 1, dtype=bool)
            bool_changes = np.zeros(n + 1, dtype=bool)
            if n:
                int_changes[1:] = np.any(int_in[1:] != int_in[:-1], axis=1)
                bool_changes[1:] = np.any(bool_in[1:] != bool_in[:-1], axis=1)
            k_setup = self._setup_steps(schedule)
            rows = slice(0, k_setup + 1)
            setup_key = (schedule.start_time, schedule.step_size, k_setup,
                         real_in[rows].tobytes(), int_in[rows].tobytes(), bool_in[rows].tobytes())
            hits = np.flatnonzero(schedule.discrete_values(["coord_system_set"], [0])[:, 0] != 0)
            tables = (schedule.times, real_in, int_in, bool_in, int_changes, bool_changes)
            for table in tables:
                table.setflags(write=False)
            return _Inputs(schedule, *tables, k_setup, setup_key, int(hits[0]) if hits.size else None)

        return _kept(self._inputs, id(schedule), make, _SCHEDULES_KEPT)

    def _run(
        self, schedule: Schedule, record_inputs: bool, progress: ProgressCallback | None, geometry: bool | None = None
    ) -> KCResult:
        if self._unzipdir is None:
            raise KcrigError("VirtualKCTestRig.run: the rig is closed")
        self._select_io(self.geometry if geometry is None else bool(geometry))
        self._progress = progress
        try:
            return self._run_schedule(schedule, record_inputs)
        finally:
            self._progress = None

    def _report(self, times: np.ndarray, k: int) -> None:
        """Tell the progress callback that sample ``k`` is done."""
        if self._progress is not None:
            self._progress(float(times[k] - times[0]), float(times[-1] - times[0]))

    def _run_schedule(self, schedule: Schedule, record_inputs: bool) -> KCResult:
        """:meth:`run` of a schedule."""
        prepared = self._inputs_of(schedule)
        times, real_in, int_in, bool_in = prepared.times, prepared.real, prepared.int, prepared.bool
        int_changes, bool_changes = prepared.int_changes, prepared.bool_changes
        n = schedule.n_steps
        h = schedule.step_size
        outputs = self._output_tables(n + 1)
        recorded_inputs = (
            {
                t: np.zeros((n + 1, block.n), dtype=block.dtype)
                for t, block in (
                    ("Real", self._in_real),
                    ("Integer", self._in_int),
                    ("Boolean", self._in_bool),
                )
            }
            if record_inputs
            else None
        )

        vehicle_bytes, vehicle_path = self._vehicle_snapshot()
        vehicle_digest = hashlib.sha256(vehicle_bytes).hexdigest()
        # What decides the state after a set-up besides its inputs: the model, the vehicle data the
        # FMU reads and every parameter it is given.
        identity = (
            self._fmu_digest,
            vehicle_path,
            vehicle_digest,
            self._par_real.values.tobytes(),
            self._par_int.values.tobytes(),
            self._par_bool.values.tobytes(),
            self._run_geometry,
        )
        self._prepare_instance()
        self._discarded_steps = 0
        self._substeps = 0
        run_mark = self.log.mark()
        started = _dt.datetime.now(_dt.UTC)
        self._needs_reset = True
        try:
            loop_args = (times, h, real_in, int_in, bool_in, int_changes, bool_changes, outputs, recorded_inputs)
            k_setup = prepared.k_setup
            key = (identity, record_inputs, *prepared.setup_key) if k_setup else None
            cached = self._setup_cache.get(key) if key is not None else None
            if cached is not None:
                # The same vehicle, parameters and set-up as an earlier run: continue from the state
                # saved after its set-up instead of settling again.
                state, prefix_out, prefix_in = cached
                fmi_call(self.log, "fmi2SetFMUstate", self._fmu.setFMUstate, state, time=float(times[k_setup]))
                for t, arr in prefix_out.items():
                    outputs[t][: k_setup + 1] = arr
                if recorded_inputs is not None and prefix_in is not None:
                    for t, arr in prefix_in.items():
                        recorded_inputs[t][: k_setup + 1] = arr
                self._setup_reused = True
                self._stepping = True
                self._report(times, k_setup)
                self._step_loop(*loop_args, first=k_setup)
            else:
                self._setup_reused = False
                self._initialize(schedule, real_in, int_in, bool_in, outputs, recorded_inputs, vehicle_path)
                self._stepping = True
                if key is not None:
                    self._step_loop(*loop_args, first=0, end=k_setup)
                    state = fmi_call(self.log, "fmi2GetFMUstate", self._fmu.getFMUstate, time=float(times[k_setup]))
                    self._setup_cache[key] = (
                        state,
                        {t: arr[: k_setup + 1].copy() for t, arr in outputs.items()},
                        None if recorded_inputs is None
                        else {t: arr[: k_setup + 1].copy() for t, arr in recorded_inputs.items()},
                    )
                self._step_loop(*loop_args, first=k_setup if key is not None else 0)
            self._stepping = False
            fmi_call(self.log, "fmi2Terminate", self._fmu.terminate, time=float(times[-1]))
        except FmuError as exc:
            self._stepping = False  # after an error only fmi2Reset or fmi2FreeInstance are allowed
            if exc.status is not None and exc.status >= 4:  # fatal: the instance is unusable
                self._free_instance()
            raise
        vehicle = {"path": vehicle_path, "sha256": vehicle_digest, "data": _json_object(vehicle_bytes)}
        return self._make_result(prepared, started, outputs, recorded_inputs, self.log.since(run_mark), vehicle)

    def _output_tables(self, rows: int) -> dict[str, np.ndarray]:
        """The tables a run reads the outputs into, ``rows`` each: views of this rig's own, kept from
        run to run (the result takes its channels from them by copy): a new 8 MB table a run cost
        its allocation and, in the step loop, the kernel's zeroing of its pages. Every row is
        written before it is read (sample 0 at initialisation or from a saved set-up)."""
        tables = self._scratch
        if tables.keys() != self._out.keys() or any(
            tables[t].shape[0] < rows or tables[t].shape[1] != block.n for t, block in self._out.items()
        ):
            tables = self._scratch = {
                t: np.empty((rows, block.n), dtype=block.dtype) for t, block in self._out.items()
            }
        return {t: table[:rows] for t, table in tables.items()}

    @staticmethod
    def _setup_steps(schedule: Schedule) -> int:
        """Number of steps of the schedule's "setup" phase when it starts the schedule, else 0. A
        schedule that is its set-up alone counts too: the run that measures a test's static loads
        saves the state the test's own run then starts from."""
        phase = schedule.phases.get("setup") if schedule.phases else None
        if phase is None or abs(phase[0] - schedule.start_time) > 1e-12:
            return 0
        k = int(round((phase[1] - schedule.start_time) / schedule.step_size))
        return k if 0 < k <= schedule.n_steps else 0

    def _clear_setup_cache(self) -> None:
        fmu, cache = self._fmu, getattr(self, "_setup_cache", {})
        for state, _, _ in cache.values():
            if fmu is not None:
                with contextlib.suppress(Exception):
                    fmu.freeFMUstate(state)
        self._setup_cache = {}

    def _prepare_instance(self) -> None:
        if self._fmu is None:
            self._instantiate()
            return
        if not self._needs_reset:
            return
        try:
            fmi_call(self.log, "fmi2Reset", self._fmu.reset)
            self._needs_reset = False
        except FmuError:
            self._free_instance()
            self._instantiate()

    def _initialize(self, schedule, real_in, int_in, bool_in, outputs, recorded_inputs, vehicle_path: str) -> None:
        fmu = self._fmu
        log = self.log
        t0 = schedule.start_time
        # No stop time: a state saved after one run's set-up serves runs of any length.
        fmi_call(log, "fmi2SetupExperiment", fmu.setupExperiment, None, t0, None, time=t0)
        if self._par_str.n:
            fmi_call(
                log, "fmi2SetString", self._par_str.set, [vehicle_path], time=t0, detail="parameter vehicle_file"
            )
        fmi_call(log, "fmi2SetReal", self._par_real.set, time=t0, detail="parameters")
        fmi_call(log, "fmi2SetInteger", self._par_int.set, time=t0, detail="parameters")
        fmi_call(log, "fmi2SetBoolean", self._par_bool.set, time=t0, detail="parameters")
        if self._par_geometry.n:
            self._par_geometry.values[:] = [int(self._run_geometry)]
            fmi_call(log, "fmi2SetBoolean", self._par_geometry.set, time=t0, detail=f"parameter {_GEOMETRY_PARAMETER}")
        fmi_call(log, "fmi2EnterInitializationMode", fmu.enterInitializationMode, time=t0)
        self._in_real.values[:] = real_in[0]
        self._in_int.values[:] = int_in[0]
        self._in_bool.values[:] = bool_in[0]
        fmi_call(log, "fmi2SetReal", self._in_real.set, time=t0, detail="inputs at t0")
        fmi_call(log, "fmi2SetInteger", self._in_int.set, time=t0, detail="inputs at t0")
        fmi_call(log, "fmi2SetBoolean", self._in_bool.set, time=t0, detail="inputs at t0")
        fmi_call(
            log,
            "fmi2ExitInitializationMode",
            fmu.exitInitializationMode,
            time=t0,
            detail="loading the vehicle and solving the initial equilibrium",
        )
        for t, block in self._out.items():
            outputs[t][0] = fmi_call(log, block.get_name, block.get, time=t0)
        if recorded_inputs is not None:
            for t, block in (("Real", self._in_real), ("Integer", self._in_int), ("Boolean", self._in_bool)):
                recorded_inputs[t][0] = fmi_call(log, block.get_name, block.get, time=t0)

    def _step_loop(
        self, times, h, real_in, int_in, bool_in, int_changes, bool_changes, outputs, recorded_inputs,
        first: int = 0, end: int | None = None,
    ):
        """Steps first .. end-1 (default all): the C loop of :mod:`kcengine.native` when it can be
        used, else the Python one."""
        n = len(times) - 1
        end = n if end is None else end
        if first >= end:
            return
        loop = self._native_plan(
            times, h, real_in, int_in, bool_in, int_changes, bool_changes, outputs, recorded_inputs
        )
        if loop is None:
            self._python_step_loop(
                times, h, real_in, int_in, bool_in, int_changes, bool_changes, outputs, recorded_inputs, first, end
            )
        else:
            self._native_step_loop(loop, times, real_in, first, end)

    def _native_plan(
        self, times, h, real_in, int_in, bool_in, int_changes, bool_changes, outputs, recorded_inputs
    ) -> native.StepLoop | None:
        """The plan of this run for the C loop, or None when the Python loop must run it.

        The C loop makes exactly the calls of :meth:`_python_step_loop`, in the same order on the same
        memory, so results are identical bit for bit. It is used when ``native_loop`` is true, the
        library loads, the time grid is ``t_0 + k * h`` (what the C loop computes), no FMI function it
        calls has been replaced on the FMPy instance (a wrapper or test double, as in
        :func:`~kcengine.fmi_io.raw_function`), and debug logging is off: the C loop hands back after
        every step with a warning, so FMU log lines stay attributed to their step, but with debug
        logging the FMU also logs at fmi2OK.
        """
        fmu = self._fmu
        if not self.native_loop or self.logging or any(name in vars(fmu) for name in native.FMI_FUNCTIONS):
            return None
        n = len(times) - 1
        if n < 1 or not np.array_equal(times, times[0] + np.arange(n + 1) * h):
            return None
        lib = native.load()
        if lib is None:
            return None
        gets = [(t, block.vr, block.n, outputs[t]) for t, block in self._out.items()]
        if recorded_inputs is not None:
            gets += [
                (t, block.vr, block.n, recorded_inputs[t])
                for t, block in (("Real", self._in_real), ("Integer", self._in_int), ("Boolean", self._in_bool))
            ]
        return native.StepLoop(
            lib,
            native.function_addresses(fmu.dll),
            fmu.component,
            float(times[0]),
            float(h),
            n,
            [
                ("Real", self._in_real.vr, self._in_real.n, real_in, None),
                ("Integer", self._in_int.vr, self._in_int.n, int_in, np.flatnonzero(int_changes)),
                ("Boolean", self._in_bool.vr, self._in_bool.n, bool_in, np.flatnonzero(bool_changes)),
            ],
            gets,
        )

    def _native_step_loop(
        self, loop: native.StepLoop, times: np.ndarray, real_in: np.ndarray, first: int = 0, end: int | None = None
    ) -> None:
        """Run ``loop`` over steps first .. end-1; on fmi2Discard of a step retry it here
        (:meth:`_retry_step`) and resume."""
        n = loop.n_steps
        end = n if end is None else end
        get_names = [block.get_name for block in self._out.values()] + ["fmi2Get (inputs)"] * 3
        log = self.log
        t_list: list[float] | None = None
        while first < end:
            mark = log.count
            report = loop.run(first, min(first + _NATIVE_CHUNK, end))
            if not report.failed:
                first = report.next_step
                self._report(times, first)
                continue
            k = report.next_step
            if t_list is None:
                t_list = times.tolist()
            if report.call == native.CALL_DO_STEP and report.status == 2 and self.max_substeps >= 2:
                try:
                    self._retry_step(k, t_list, real_in)
                except FMICallException as exc:
                    raise self._step_error("fmi2DoStep", exc.status, k, n, t_list, mark) from None
                report = loop.read_sample(k + 1)
                if not report.failed:
                    first = k + 1
                    continue
            function = get_names[report.block] if report.call == native.CALL_GET else _CALL_NAMES[report.call]
            raise self._step_error(function, report.status, k, n, t_list, mark)

    def _step_error(
        self, function: str, status: int, k: int, n: int, t_list: list[float], mark: int
    ) -> FmuError:
        """The error of a failed call in step k (t_k -> t_k+1) with the lines logged since ``mark``."""
        detail = (
            f"step {k + 1} of {n}, from t = {t_list[k]:.6g} s to t = {t_list[k + 1]:.6g} s"
            if function == "fmi2DoStep"
            else f"sample {k + 1} of {n} (t = {t_list[k + 1]:.6g} s)"
        )
        messages = self.log.since(mark) or self.log.tail(10)
        return FmuError(function, status, t_list[k], messages, detail)

    def _python_step_loop(
        self, times, h, real_in, int_in, bool_in, int_changes, bool_changes, outputs, recorded_inputs,
        first: int = 0, end: int | None = None,
    ):
        fmu = self._fmu
        component = fmu.component
        do_step = raw_function(fmu, "fmi2DoStep")
        t_list = times.tolist()
        n = len(t_list) - 1
        in_real, in_int, in_bool = self._in_real, self._in_int, self._in_bool
        real_base, real_row = real_in.ctypes.data, real_in.strides[0]
        int_base, int_row = int_in.ctypes.data, int_in.strides[0]
        bool_base, bool_row = bool_in.ctypes.data, bool_in.strides[0]
        out_blocks = [
            (block, outputs[t].ctypes.data, outputs[t].strides[0])
            for t, block in self._out.items()
            if block.n
        ]
        int_ch = np.flatnonzero(int_changes).tolist()
        bool_ch = np.flatnonzero(bool_changes).tolist()
        int_set = set(int_ch)
        bool_set = set(bool_ch)
        log = self.log
        k = 0
        step_mark = log.count
        function = "fmi2SetReal"
        try:
            for k in range(first, n if end is None else end):
                k1 = k + 1
                step_mark = log.count
                function = "fmi2SetReal"
                in_real.set_at(real_base + real_row * k1)
                if k1 in int_set:
                    function = "fmi2SetInteger"
                    in_int.set_at(int_base + int_row * k1)
                if k1 in bool_set:
                    function = "fmi2SetBoolean"
                    in_bool.set_at(bool_base + bool_row * k1)
                function = "fmi2DoStep"
                try:
                    check_status("fmi2DoStep", do_step(component, t_list[k], h, 1))
                except FMICallException as exc:
                    if exc.status != 2 or self.max_substeps < 2:
                        raise
                    self._retry_step(k, t_list, real_in)
                for block, base, row in out_blocks:
                    function = block.get_name
                    block.get_at(base + row * k1)
                if k1 % _PYTHON_PROGRESS_STEPS == 0 or k1 == n:
                    self._report(times, k1)
                if recorded_inputs is not None:
                    function = "fmi2Get (inputs)"
                    for t, block in (("Real", in_real), ("Integer", in_int), ("Boolean", in_bool)):
                        recorded_inputs[t][k1] = block.get()
        except FMICallException as exc:
            raise self._step_error(function, exc.status, k, n, t_list, step_mark) from None

    def _retry_step(self, k: int, t_list: list[float], real_in: np.ndarray) -> None:
        """After fmi2Discard of the step t_k -> t_k+1: reach t_k+1 in smaller steps.

        The FMU's time stays at the start of a discarded step, so the remaining interval is split
        into 2, 4, ... up to ``max_substeps`` pieces, with the Real inputs interpolated linearly
        between samples k and k+1 (Integer/Boolean inputs already hold their sample k+1 values).
        """
        fmu = self._fmu
        t0, t1 = t_list[k], t_list[k + 1]
        row0, row1 = real_in[k], real_in[k + 1]
        current = t0
        pieces = 2
        eps = 1e-9 * max(1.0, abs(t1))
        while current < t1 - eps:
            end = min(current + (t1 - t0) / pieces, t1)
            if t1 - end < eps:
                end = t1
            self._in_real.values[:] = row0 + (row1 - row0) * ((end - t0) / (t1 - t0))
            self._in_real.set()
            try:
                fmu.fmi2DoStep(fmu.component, current, end - current, 1)
            except FMICallException as exc:
                if exc.status != 2:
                    raise
                pieces *= 2
                if pieces > self.max_substeps:
                    raise
                continue
            self._substeps += 1
            current = end
        self._discarded_steps += 1

    def _make_result(self, prepared: _Inputs, started, outputs, recorded_inputs, log_lines, vehicle) -> KCResult:
        schedule = prepared.schedule
        scales, runs = self._gather
        data = np.empty((schedule.n_samples, len(self._channels)), dtype=np.float64)
        real_runs = [(k, j, count) for t, k, j, count in runs if t == "Real"]
        if real_runs:
            native.scale_runs(native.load() if self.native_loop else None, outputs["Real"], data,
                              np.array(real_runs), scales)
        for t, k, j, count in runs:
            if t != "Real":
                np.multiply(outputs[t][:, j : j + count], scales[k : k + count], out=data[:, k : k + count])

        lock_index = self._lock_index(prepared, outputs)
        offsets: dict[str, float] = {}
        for ch in self._channels:
            if ch.setup_variable and ch.setup_variable in self._output_index:
                if lock_index is None:
                    offsets[ch.name] = math.nan
                else:
                    t, j = self._output_index[ch.setup_variable]
                    offsets[ch.name] = float(float(outputs[t][lock_index, j]) * ch.scale)
        inputs: dict[str, np.ndarray] = {}
        if recorded_inputs is not None:
            for t, variables in (
                ("Real", self._real_inputs),
                ("Integer", self._int_inputs),
                ("Boolean", self._bool_inputs),
            ):
                for j, var in enumerate(variables):
                    inputs[var.name] = recorded_inputs[t][:, j].astype(np.float64)
        warnings = sum(1 for line in log_lines if line.startswith("[Warning]"))
        vehicle_name = str((vehicle["data"] or {}).get("name", ""))
        metadata = {
            "vehicle": vehicle_name,
            "vehicle_file": vehicle["path"] or "(FMU resources/vehicle.json)",
            "vehicle_sha256": vehicle["sha256"],
            "vehicle_data": vehicle["data"],
            "schedule_data": schedule.to_record(),
            "schedule": schedule.name,
            "start_time": schedule.start_time,
            "stop_time": schedule.stop_time,
            "sample_rate": schedule.sample_rate,
            "sampling": schedule.sampling["mode"],  # "rate" or "per loop"
            "samples_per_loop": schedule.sampling["samples_per_loop"],
            "loop_time": schedule.sampling["loop_time"],
            "fmu": str(self.fmu_path),
            "fmu_guid": self.guid,
            "fmu_sha256": self._fmu_digest,
            "fmu_version": self.fmu_version,
            "fmu_generation_tool": self.model_description.generationTool or "",
            "parameters": dict(self.parameters),
            "geometry": self._run_geometry,
            "setup_reused": self._setup_reused,
            "date": started.isoformat(timespec="seconds"),
            "setup_sample": lock_index,
            "fmu_warnings": warnings,
            "discarded_steps": self._discarded_steps,
            "substeps": self._substeps,
        }
        return KCResult(
            prepared.times,
            data,
            self._channels,
            setup_offsets=offsets,
            phases=schedule.phases,
            vehicle_name=vehicle_name,
            metadata=metadata,
            log=log_lines,
            inputs=inputs,
            schedule=schedule,
        )

    def _lock_index(self, prepared: _Inputs, outputs: Mapping[str, np.ndarray]) -> int | None:
        """The sample at which the set-up references are stored.

        The first sample with ``setup.locked`` true when the FMU has that output, else the first
        sample at which ``coord_system_set`` is true; None if neither happens.
        """
        where = self._output_index.get("setup.locked")
        if where is not None:
            hits = np.flatnonzero(outputs[where[0]][:, where[1]] != 0)
            if hits.size:
                return int(hits[0])
        return prepared.coord_lock


def _start(var: Variable) -> float:
    if var.start is None or isinstance(var.start, str):
        return 0.0
    return float(var.start)


def measured_setup_values(result: KCResult) -> SetupValues:
    """The set-up values a run recorded at its set-up sample (static pad loads, wheel-centre
    positions); the run must have locked its axes."""
    if result.metadata.get("setup_sample") is None:
        raise KcrigError("measured_setup_values: the run never locked the axes (no set-up sample)")
    k = int(result.metadata["setup_sample"])

    def per_corner(variable: str, scale: float) -> dict[str, float]:
        return {c: float(result.get_channel(f"{c}.{variable}")[k]) * scale for c in CORNERS}

    return SetupValues(
        fz=per_corner("Fz_setup", 1.0),
        wc_x=per_corner("wc_x_setup", 1e-3),  # channels in mm
        wc_y=per_corner("wc_y_setup", 1e-3),
    )


def run_test(
    rig: VirtualKCTestRig,
    test: KCTest,
    record_inputs: bool = False,
    progress: ProgressCallback | None = None,
    geometry: bool | None = None,
) -> KCResult:
    """Run ``test`` on ``rig`` (:meth:`VirtualKCTestRig.run_plan` of its :func:`plan_test`)."""
    return rig.run_plan(plan_test(test, rig.catalog), record_inputs, progress, geometry)


def run_sequence(
    rig: VirtualKCTestRig,
    tests: Sequence[KCTest],
    record_inputs: bool = False,
    progress: ProgressCallback | None = None,
    geometry: bool | None = None,
) -> KCResult:
    """Run several tests as one chain of events (one set-up, state carried from test to test: the
    settled position, stored references, friction and damping history). Each test starts with a hold:
    one sample for its switches and control matrix, one for its modes, then its hold time. Set-up
    values for relative amplitudes come from the first test's set-up. Metadata gains ``sequence``
    (the test numbers)."""
    return rig.run_plan(plan_sequence(tests, rig.catalog), record_inputs, progress, geometry)


def _json_object(data: bytes) -> dict[str, Any] | None:
    """The vehicle data as parsed JSON (None when it is not a JSON object: the FMU then refuses it)."""
    try:
        value = json.loads(data.decode("utf-8-sig"))
    except (UnicodeDecodeError, ValueError):
        return None
    return value if isinstance(value, dict) else None


def _json_name(data: bytes) -> str:
    return str((_json_object(data) or {}).get("name", ""))
