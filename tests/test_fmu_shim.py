"""Tests of the FMU build chain and the FMI 2.0 shim, on the EMPTY model (fmu/empty).

The empty model computes nothing, so everything observed here is the shim's behaviour: call sequence,
value-reference and causality checks, range checks, FMU state, logging, resources. The session fixture
builds the FMU with fmu/build.py, as a user would.
"""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
import zipfile
from collections.abc import Iterator
from ctypes import byref
from dataclasses import dataclass
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2CoSimulation,
    fmi2Discard,
    fmi2DoStepStatus,
    fmi2Error,
    fmi2LastSuccessfulTime,
    fmi2ModelExchange,
    fmi2StepFinishedTYPE,
    fmi2Terminated,
)
from fmpy.logging import addLoggerProxy
from fmpy.model_description import ModelDescription, ScalarVariable, read_build_description
from fmpy.validation import validate_fmu

ROOT = Path(__file__).resolve().parents[1]
BUILD = ROOT / "fmu" / "build"
GEN = BUILD / "gen"
EMPTY_FMU = BUILD / "VirtualKCRigEmpty.fmu"
EMPTY_ASAN_FMU = BUILD / "VirtualKCRigEmpty-asan.fmu"
C_CODE = Path(os.path.dirname(fmpy.__file__)) / "c-code"
CORNERS = ("FL", "FR", "RL", "RR")
SAN_FLAGS = ["-std=c99", "-g", "-O1", "-fno-omit-frame-pointer", "-fsanitize=address,undefined",
             "-fno-sanitize-recover=all", "-Wall", "-Wextra", "-Werror"]


def _build(*args: str) -> None:
    result = subprocess.run([sys.executable, str(ROOT / "fmu" / "build.py"), *args], cwd=ROOT,
                            capture_output=True, text=True, check=False)
    assert result.returncode == 0, f"fmu/build.py {' '.join(args)} failed:\n{result.stdout}{result.stderr}"


@pytest.fixture(scope="session")
def empty_fmu() -> Path:
    """The empty-model FMU, built by fmu/build.py."""
    _build("--variant", "empty")
    return EMPTY_FMU


@pytest.fixture(scope="session")
def unzipdir(empty_fmu: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The empty FMU extracted into a folder whose name needs percent-encoding in a URI."""
    target = tmp_path_factory.mktemp("fmu") / "dir with space %41"
    extract(str(empty_fmu), str(target))
    return target


@pytest.fixture(scope="session")
def md(empty_fmu: Path) -> ModelDescription:
    """The model description of the empty FMU."""
    return read_model_description(str(empty_fmu))


@dataclass(frozen=True)
class Picks:
    """Variables of each kind, chosen from the model description so the tests follow variables.csv."""

    real_par: ScalarVariable  # a bounded Real parameter
    int_par: ScalarVariable  # a bounded Integer parameter
    str_par: ScalarVariable  # a String parameter
    real_in: tuple[ScalarVariable, ...]  # bounded Real inputs (at least two)
    int_in: ScalarVariable  # a bounded Integer input
    bool_in: ScalarVariable  # a Boolean input
    output: ScalarVariable  # a Real output
    int_out: ScalarVariable  # an Integer output


def _bounded(v: ScalarVariable) -> bool:
    return v.min is not None and v.max is not None


@pytest.fixture(scope="session")
def picks(md: ModelDescription) -> Picks:
    """One variable of each kind the tests need."""
    def first(vtype: str, causality: str, bounded: bool = False) -> ScalarVariable:
        return next(v for v in md.modelVariables
                    if v.type == vtype and v.causality == causality and (_bounded(v) or not bounded))

    real_in = tuple(v for v in md.modelVariables if v.type == "Real" and v.causality == "input" and _bounded(v))
    assert len(real_in) >= 2
    return Picks(first("Real", "parameter", True), first("Integer", "parameter", True), first("String", "parameter"),
                 real_in, first("Integer", "input", True), first("Boolean", "input"), first("Real", "output"),
                 first("Integer", "output"))


def inside(v: ScalarVariable, fraction: float) -> float:
    """A value of the bounded variable v at the given fraction of its range."""
    return float(v.min) + fraction * (float(v.max) - float(v.min))


def range_text(v: ScalarVariable) -> str:
    """The range as the shim prints it: [min, max] unit (%.10g)."""
    if v.type == "Integer":
        return f"[{int(v.min)}, {int(v.max)}]"
    unit = f" {v.unit}" if v.unit else ""
    return f"[{float(v.min):.10g}, {float(v.max):.10g}]{unit}"


class Slave:
    """An FMU2Slave with a logger that records (status, message) pairs.

    The message is taken as the FMU passed it (a '%' appears doubled, per the printf rule of the FMI
    logger) unless printf_proxy is set.
    """

    def __init__(self, unzipdir: Path, md: ModelDescription, name: str = "shim", guid: str | None = None,
                 logging_on: bool = True, printf_proxy: bool = False) -> None:
        self.md = md
        self.vars = {v.name: v for v in md.modelVariables}
        self.messages: list[tuple[int, str]] = []

        def logger(env, instance, status, category, message):
            self.messages.append((status, message.decode()))

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
        callbacks.stepFinished = fmi2StepFinishedTYPE()
        if printf_proxy:  # FMPy's C proxy formats the message like a C master; it is one global slot
            addLoggerProxy(byref(callbacks))
        self.callbacks = callbacks  # keep the ctypes callbacks alive
        self.fmu = FMU2Slave(guid=guid or md.guid, unzipDirectory=str(unzipdir),
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate(callbacks=callbacks, loggingOn=logging_on)

    def vr(self, name: str) -> int:
        return self.vars[name].valueReference

    def init(self, start: float = 0.0, stop: float | None = None) -> None:
        self.fmu.setupExperiment(startTime=start, stopTime=stop)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def real(self, name: str) -> float:
        return self.fmu.getReal([self.vr(name)])[0]

    def last_error(self) -> str:
        errors = [m for s, m in self.messages if s >= fmi2Error]
        assert errors, f"no error was logged; messages: {self.messages}"
        return errors[-1]

    def time(self) -> float:
        return self.fmu.getRealStatus(fmi2LastSuccessfulTime)

    def free(self) -> None:
        self.fmu.freeInstance()


@pytest.fixture
def slave(unzipdir: Path, md: ModelDescription) -> Iterator[Slave]:
    """A fresh instance of the empty FMU (instantiated, logging on)."""
    s = Slave(unzipdir, md)
    try:
        yield s
    finally:
        s.free()


def _refused(call, *args) -> FMICallException:
    with pytest.raises(FMICallException) as info:
        call(*args)
    assert info.value.status == fmi2Error
    return info.value


# --------------------------------------------------------------------------------------------------------
# build chain and model description

def test_fmpy_validate_passes(empty_fmu: Path) -> None:
    assert validate_fmu(str(empty_fmu)) == []


def test_fmu_contents(empty_fmu: Path) -> None:
    with zipfile.ZipFile(empty_fmu) as zf:
        names = set(zf.namelist())
        assert zf.read("resources/vehicle.json") == (ROOT / "vehicles" / "compact_car.json").read_bytes()
        assert zf.read("resources/vehicle_schema.csv") == (ROOT / "kcengine/data/vehicle_schema.csv").read_bytes()
    for required in ("modelDescription.xml", "binaries/linux64/VirtualKCRig.so", "sources/fmi2_shim.c",
                     "sources/model.c", "sources/model.h", "sources/model_api.h", "sources/kc_variables.c",
                     "sources/kc_variables.h", "sources/buildDescription.xml"):
        assert required in names
    assert not any(n.startswith("sources/fmi2") and n.endswith(".h") for n in names), "FMI headers are not shipped"


def test_only_fmi_functions_are_exported(empty_fmu: Path, tmp_path: Path) -> None:
    with zipfile.ZipFile(empty_fmu) as zf:
        zf.extract("binaries/linux64/VirtualKCRig.so", tmp_path)
    out = subprocess.run(["nm", "-D", "--defined-only", str(tmp_path / "binaries/linux64/VirtualKCRig.so")],
                         capture_output=True, text=True, check=True).stdout
    exported = {line.split()[-1] for line in out.splitlines() if " T " in line}
    assert exported and all(name.startswith("fmi2") for name in exported), exported
    assert {"fmi2Instantiate", "fmi2DoStep", "fmi2SerializeFMUstate", "fmi2GetRealStatus"} <= exported


def test_model_description_attributes(md: ModelDescription) -> None:
    cs = md.coSimulation
    assert md.fmiVersion == "2.0"
    assert cs.modelIdentifier == "VirtualKCRig"
    assert cs.canHandleVariableCommunicationStepSize
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert cs.canNotUseMemoryManagementFunctions
    assert not cs.needsExecutionTool
    assert md.variableNamingConvention == "structured"
    units = {u.name: u for u in md.unitDefinitions}
    assert {"m", "rad", "N", "N.m", "N/m", "s"} <= set(units)
    assert [(d.name, d.factor) for d in units["m"].displayUnits] == [("mm", 1000.0)]
    assert [(d.name, d.factor) for d in units["rad"].displayUnits] == [("deg", 57.29577951308232)]
    assert (units["N.m"].baseUnit.kg, units["N.m"].baseUnit.m, units["N.m"].baseUnit.s) == (1, 2, -2)


def test_variables_follow_the_table(md: ModelDescription, picks: Picks) -> None:
    byname = {v.name: v for v in md.modelVariables}
    toe = [byname[f"{c}.toe"] for c in CORNERS]
    assert [v.valueReference for v in toe] == list(range(toe[0].valueReference, toe[0].valueReference + 4))
    assert (toe[0].unit, toe[0].displayUnit, toe[0].causality, toe[0].start) == ("rad", "deg", "output", None)
    for v in md.modelVariables:
        if v.unit in ("m", "rad"):
            assert v.displayUnit == {"m": "mm", "rad": "deg"}[v.unit]
        if v.causality in ("parameter", "input"):
            assert v.start is not None, v.name
        if v.causality == "output":
            assert v.start is None, v.name
    x = picks.real_in[0]
    assert float(x.min) <= float(x.start) <= float(x.max)
    # value references per type are 0..n-1
    for vtype in ("Real", "Integer", "Boolean", "String"):
        refs = sorted(v.valueReference for v in md.modelVariables if v.type == vtype)
        assert refs == list(range(len(refs)))
    inputs = {v for v in md.modelVariables if v.causality == "input"}
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    assert [u.variable for u in md.outputs] == outputs
    for unknown in md.outputs:
        assert set(unknown.dependencies) == inputs
        assert set(unknown.dependenciesKind) == {"dependent"}
    assert {u.variable for u in md.initialUnknowns} == set(outputs)


def test_generated_header_matches_model_description(md: ModelDescription) -> None:
    header = (GEN / "kc_variables.h").read_text()
    assert f'#define KC_MODEL_GUID "{md.guid}"' in header
    for vtype in ("Real", "Integer", "Boolean", "String"):
        n = sum(1 for v in md.modelVariables if v.type == vtype)
        assert f"#define KC_N_{vtype.upper()} {n}\n" in header
    for v in md.modelVariables:
        assert f"#define VR_{v.name.upper().replace('.', '_')} {v.valueReference}\n" in header


def test_generated_header_compiles_alone_and_twice(tmp_path: Path) -> None:
    src = tmp_path / "use_header.c"
    src.write_text('#include "kc_variables.h"\n#include "kc_variables.h"\n'
                   "int main(void) { return kc_real_vars[VR_FL_TOE].has_start + VR_CORNER_TOE(3) - VR_RR_TOE; }\n")
    subprocess.run(["gcc", "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", f"-I{GEN}", str(src),
                    str(GEN / "kc_variables.c"), "-o", str(tmp_path / "use_header")], check=True)
    assert subprocess.run([str(tmp_path / "use_header")], check=False).returncode == 0


def test_build_description_lists_the_sources(empty_fmu: Path, unzipdir: Path, md: ModelDescription) -> None:
    configurations = read_build_description(str(unzipdir / "sources" / "buildDescription.xml"), validate=True)
    files = configurations[0].sourceFileSets[0].sourceFiles
    assert configurations[0].modelIdentifier == "VirtualKCRig"
    assert sorted(files) == sorted(md.buildConfigurations[0].sourceFileSets[0].sourceFiles)
    assert sorted(files) == sorted(p.name for p in (unzipdir / "sources").glob("*.c"))


def test_fmpy_builds_the_binary_from_sources(unzipdir: Path, md: ModelDescription, tmp_path: Path) -> None:
    from fmpy.build import build_platform_binary

    copy = tmp_path / "from_sources"
    shutil.copytree(unzipdir, copy)
    shutil.rmtree(copy / "binaries")
    (tmp_path / "cmake").mkdir()
    build_platform_binary(copy, build_dir=tmp_path / "cmake")
    assert (copy / "binaries" / "linux64" / "VirtualKCRig.so").is_file()
    result = simulate_fmu(str(copy), stop_time=0.1, step_size=0.05, output_interval=0.05)
    assert np.allclose(result["time"], [0.0, 0.05, 0.1])


def test_generator_reports_the_line(tmp_path: Path) -> None:
    csv = tmp_path / "variables.csv"
    csv.write_text("# comment\nname,type,causality,variability,unit,start,min,max,description\n"
                   "a,Real,input,continuous,m,abc,,,\"x\"\n")
    result = subprocess.run([sys.executable, str(ROOT / "fmu/tools/gen_variables.py"), str(tmp_path / "out"),
                             "--variables", str(csv)], capture_output=True, text=True, check=False)
    assert result.returncode == 1
    assert f"{csv}:3" in result.stderr and "'start'" in result.stderr and "'abc'" in result.stderr


def test_generator_rejects_colliding_macros(tmp_path: Path) -> None:
    csv = tmp_path / "variables.csv"
    csv.write_text("name,type,causality,variability,unit,start,min,max,description\n"
                   "s,String,parameter,fixed,,,,,d\nb,Boolean,input,discrete,,false,,,d\n"
                   "i,Integer,input,discrete,,0,,,d\ntable_z,Real,input,continuous,m,0,,,d\n"
                   "table.z,Real,output,continuous,m,,,,d\n")
    result = subprocess.run([sys.executable, str(ROOT / "fmu/tools/gen_variables.py"), str(tmp_path / "out"),
                             "--variables", str(csv)], capture_output=True, text=True, check=False)
    assert result.returncode == 1 and "VR_TABLE_Z" in result.stderr and "table.z" in result.stderr


# --------------------------------------------------------------------------------------------------------
# simulation and stepping

def test_simulate_fmu_runs(empty_fmu: Path, picks: Picks) -> None:
    names = [picks.output.name, picks.int_out.name]
    result = simulate_fmu(str(empty_fmu), stop_time=0.5, step_size=0.1, output_interval=0.1, output=names)
    assert np.allclose(result["time"], np.linspace(0.0, 0.5, 6))
    assert np.all(result[names[0]] == 0.0) and np.all(result[names[1]] == 0)


def test_variable_step_sizes(slave: Slave) -> None:
    slave.init(start=1.0)
    t = 1.0
    for h in (0.1, 0.001, 0.25, 1e-6, 2.0, 0.0375):
        slave.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
        assert slave.time() == pytest.approx(t, abs=1e-15)
    slave.fmu.terminate()


def test_communication_point_drift_is_tolerated(slave: Slave) -> None:
    slave.init()
    t = 0.0
    for _ in range(1000):  # t accumulates rounding error; the FMU's time follows the master's grid
        slave.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=0.001)
        t += 0.001
    slave.fmu.doStep(currentCommunicationPoint=1.0 + 1e-12, communicationStepSize=0.001)
    error = _refused(slave.fmu.doStep, 1.001 + 1e-6, 0.001)
    assert error.function == "fmi2DoStep"
    assert "currentCommunicationPoint" in slave.last_error() and "1.001" in slave.last_error()


@pytest.mark.parametrize("h", [0.0, -0.1, math.nan])
def test_nonpositive_step_is_refused(slave: Slave, h: float) -> None:
    slave.init()
    _refused(slave.fmu.doStep, 0.0, h)
    assert "communicationStepSize > 0" in slave.last_error()


def test_step_past_stop_time_is_refused(slave: Slave) -> None:
    slave.init(stop=1.0)
    slave.fmu.doStep(0.0, 1.0 - 1e-12)
    _refused(slave.fmu.doStep, 1.0, 0.5)
    assert "stop time" in slave.last_error()


def test_illegal_call_sequence(slave: Slave) -> None:
    _refused(slave.fmu.doStep, 0.0, 0.1)
    assert "illegal call sequence" in slave.last_error() and "instantiated" in slave.last_error()


def test_error_state_refuses_steps_until_reset(slave: Slave, picks: Picks) -> None:
    slave.init()
    _refused(slave.fmu.setReal, [picks.real_in[0].valueReference], [math.inf])
    _refused(slave.fmu.doStep, 0.0, 0.1)
    assert "error state" in slave.last_error()
    slave.fmu.reset()
    slave.init()
    slave.fmu.doStep(0.0, 0.1)


# --------------------------------------------------------------------------------------------------------
# get / set

def test_start_values_and_roundtrip(slave: Slave, picks: Picks) -> None:
    p, q = picks.real_par, picks.int_par
    x, y = picks.real_in[0], picks.real_in[1]
    assert slave.fmu.getReal([p.valueReference]) == [float(p.start)]
    assert slave.fmu.getInteger([q.valueReference]) == [int(q.start)]
    assert slave.fmu.getBoolean([picks.bool_in.valueReference]) == [picks.bool_in.start in ("true", "1")]
    assert slave.fmu.getString([picks.str_par.valueReference]) == [(picks.str_par.start or "").encode()]
    slave.fmu.setString([picks.str_par.valueReference], ["my car.json"])
    slave.fmu.setReal([p.valueReference], [inside(p, 0.5)])
    slave.fmu.setInteger([q.valueReference], [int(q.max)])
    slave.init()
    slave.fmu.setReal([x.valueReference, y.valueReference], [inside(x, 0.9), inside(y, 0.1)])
    slave.fmu.setInteger([picks.int_in.valueReference], [int(picks.int_in.max)])
    slave.fmu.setBoolean([picks.bool_in.valueReference], [True])
    slave.fmu.doStep(0.0, 0.1)
    assert slave.fmu.getReal([x.valueReference, y.valueReference]) == [inside(x, 0.9), inside(y, 0.1)]
    assert slave.fmu.getInteger([picks.int_in.valueReference]) == [int(picks.int_in.max)]
    assert slave.fmu.getBoolean([picks.bool_in.valueReference]) == [True]
    assert slave.fmu.getString([picks.str_par.valueReference]) == [b"my car.json"]
    assert slave.fmu.getReal([p.valueReference]) == [inside(p, 0.5)]
    assert slave.fmu.getInteger([q.valueReference]) == [int(q.max)]


def test_parameter_after_initialization_is_refused(slave: Slave, picks: Picks) -> None:
    slave.init()
    _refused(slave.fmu.setReal, [picks.real_par.valueReference], [float(picks.real_par.start)])
    message = slave.last_error()
    assert picks.real_par.name in message and "parameter" in message and "fmi2ExitInitializationMode" in message


def test_string_parameter_after_initialization_is_refused(slave: Slave, picks: Picks) -> None:
    slave.init()
    _refused(slave.fmu.setString, [picks.str_par.valueReference], ["x.json"])
    assert picks.str_par.name in slave.last_error()


def test_nan_input_is_refused_naming_the_variable(slave: Slave, picks: Picks) -> None:
    slave.init()
    x = picks.real_in[0]
    _refused(slave.fmu.setReal, [x.valueReference], [math.nan])
    message = slave.last_error()
    assert f"{x.name} = nan" in message and "not a finite number" in message and range_text(x) in message


def test_out_of_range_real_is_refused(slave: Slave, picks: Picks) -> None:
    p = picks.real_par
    value = float(p.max) * 2 if float(p.max) > 0 else float(p.max) + 1
    _refused(slave.fmu.setReal, [p.valueReference], [value])
    message = slave.last_error()
    assert f"{p.name} = {value:.10g} is out of range" in message and range_text(p) in message


def test_out_of_range_integer_input_is_refused(slave: Slave, picks: Picks) -> None:
    slave.init()
    i = picks.int_in
    _refused(slave.fmu.setInteger, [i.valueReference], [int(i.max) + 1])
    message = slave.last_error()
    assert f"{i.name} = {int(i.max) + 1} is out of range" in message and range_text(i) in message


def test_out_of_range_integer_parameter_is_refused(slave: Slave, picks: Picks) -> None:
    q = picks.int_par
    _refused(slave.fmu.setInteger, [q.valueReference], [int(q.min) - 1])
    assert f"{q.name} = {int(q.min) - 1}" in slave.last_error() and range_text(q) in slave.last_error()


def test_output_is_not_settable(slave: Slave, picks: Picks) -> None:
    slave.init()
    _refused(slave.fmu.setReal, [picks.output.valueReference], [0.0])
    assert picks.output.name in slave.last_error() and "an output" in slave.last_error()


def test_refused_set_changes_nothing(slave: Slave, picks: Picks) -> None:
    slave.init()
    x, y = picks.real_in[0], picks.real_in[1]
    _refused(slave.fmu.setReal, [x.valueReference, y.valueReference], [inside(x, 0.8), float(y.max) + 1.0])
    assert slave.fmu.getReal([x.valueReference]) == [float(x.start)]
    assert y.name in slave.last_error()


def test_bad_value_reference_is_refused(slave: Slave, md: ModelDescription) -> None:
    n_real = sum(1 for v in md.modelVariables if v.type == "Real")
    _refused(slave.fmu.getReal, [0, n_real])
    assert f"vr[1] = {n_real} is not a Real value reference" in slave.last_error()


def test_too_long_string_is_refused(slave: Slave, picks: Picks) -> None:
    _refused(slave.fmu.setString, [picks.str_par.valueReference], ["x" * 5000])
    assert picks.str_par.name in slave.last_error() and "5000" in slave.last_error()


# --------------------------------------------------------------------------------------------------------
# FMU state

def test_get_set_state_and_serialize_roundtrip(slave: Slave, picks: Picks) -> None:
    slave.init()
    x = picks.real_in[0]
    vr = x.valueReference
    slave.fmu.setReal([vr], [inside(x, 0.7)])
    slave.fmu.doStep(0.0, 0.5)
    state = slave.fmu.getFMUState()
    data = slave.fmu.serializeFMUState(state)
    slave.fmu.setReal([vr], [inside(x, 0.2)])
    slave.fmu.doStep(0.5, 0.25)
    assert slave.time() == 0.75
    slave.fmu.setFMUState(state)
    assert (slave.fmu.getReal([vr])[0], slave.time()) == (inside(x, 0.7), 0.5)
    slave.fmu.doStep(0.5, 0.25)
    restored = slave.fmu.deserializeFMUState(data)
    slave.fmu.setFMUState(restored)
    assert (slave.fmu.getReal([vr])[0], slave.time()) == (inside(x, 0.7), 0.5)
    slave.fmu.deserializeFMUState(data, state)  # reuse an existing state
    slave.fmu.freeFMUState(state)
    slave.fmu.freeFMUState(restored)
    slave.fmu.doStep(0.5, 0.1)


def test_state_restores_the_phase(slave: Slave, picks: Picks) -> None:
    state = slave.fmu.getFMUState()  # saved in the instantiated phase
    slave.init()
    slave.fmu.setFMUState(state)
    slave.fmu.setReal([picks.real_par.valueReference], [inside(picks.real_par, 0.5)])  # settable again
    slave.fmu.freeFMUState(state)


def test_state_restore_recovers_from_error(slave: Slave, picks: Picks) -> None:
    slave.init()
    state = slave.fmu.getFMUState()
    _refused(slave.fmu.setInteger, [picks.int_in.valueReference], [int(picks.int_in.max) + 5])
    slave.fmu.setFMUState(state)
    slave.fmu.doStep(0.0, 0.1)
    slave.fmu.freeFMUState(state)


@pytest.mark.parametrize("damage", ["magic", "guid", "truncate", "extend"])
def test_corrupt_serialized_state_is_refused(slave: Slave, damage: str) -> None:
    slave.init()
    state = slave.fmu.getFMUState()
    data = bytearray(slave.fmu.serializeFMUState(state))
    slave.fmu.freeFMUState(state)
    if damage == "magic":
        data[0] ^= 0xFF
    elif damage == "guid":
        data[9] = ord("0") if data[9] != ord("0") else ord("1")
    elif damage == "truncate":
        data = data[:-1]
    else:
        data += b"\0"
    _refused(slave.fmu.deserializeFMUState, bytes(data))
    expected = {"magic": "magic", "guid": "GUID", "truncate": "bytes", "extend": "bytes"}[damage]
    assert expected in slave.last_error()


# --------------------------------------------------------------------------------------------------------
# instances, instantiation, logging, unsupported functions

def test_two_instances_are_independent(unzipdir: Path, md: ModelDescription, picks: Picks) -> None:
    x = picks.real_in[-1]
    a = Slave(unzipdir, md, name="a")
    b = Slave(unzipdir, md, name="b")
    try:
        a.init()
        b.fmu.setupExperiment(startTime=10.0)
        b.fmu.enterInitializationMode()
        b.fmu.setReal([x.valueReference], [inside(x, 0.1)])
        b.fmu.exitInitializationMode()
        a.fmu.setReal([x.valueReference], [inside(x, 0.6)])
        a.fmu.doStep(0.0, 0.5)
        b.fmu.doStep(10.0, 0.25)
        assert (a.real(x.name), a.time()) == (inside(x, 0.6), 0.5)
        assert (b.real(x.name), b.time()) == (inside(x, 0.1), 10.25)
        _refused(a.fmu.setReal, [x.valueReference], [math.nan])  # a in the error state, b unaffected
        assert a.real(x.name) == inside(x, 0.6)
        b.fmu.doStep(10.25, 0.25)
        assert not any(s >= fmi2Error for s, _ in b.messages), b.messages
    finally:
        a.free()
    b.fmu.doStep(10.5, 0.25)
    b.free()


def test_wrong_guid_fails_cleanly(unzipdir: Path, md: ModelDescription) -> None:
    wrong = "{00000000-0000-0000-0000-000000000000}"
    with pytest.raises(Exception, match="Failed to instantiate"):
        Slave(unzipdir, md, guid=wrong)
    # instantiate again by hand to see the message
    messages: list[str] = []
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(lambda env, name, status, cat, msg: messages.append(msg.decode()))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(unzipdir), modelIdentifier="VirtualKCRig")
    uri = (unzipdir / "resources").as_uri().encode()
    assert fmu.fmi2Instantiate(b"x", fmi2CoSimulation, wrong.encode(), uri, byref(callbacks), 0, 0) is None
    assert fmu.fmi2Instantiate(b"x", fmi2ModelExchange, md.guid.encode(), uri, byref(callbacks), 0, 0) is None
    assert fmu.fmi2Instantiate(b"", fmi2CoSimulation, md.guid.encode(), uri, byref(callbacks), 0, 0) is None
    assert fmu.fmi2Instantiate(b"x", fmi2CoSimulation, md.guid.encode(), b"http://host/r", byref(callbacks), 0,
                               0) is None
    assert "wrong GUID" in messages[0] and md.guid in messages[0] and wrong in messages[0]
    assert "co-simulation only" in messages[1]
    assert "instance name" in messages[2]
    assert "fmuResourceLocation" in messages[3]
    fmu.freeLibrary()


def test_resource_location_is_decoded(unzipdir: Path, md: ModelDescription) -> None:
    s = Slave(unzipdir, md, printf_proxy=True)
    try:
        expected = f"resources at '{unzipdir / 'resources'}'"
        assert any(expected in m for _, m in s.messages), s.messages
    finally:
        s.free()


def test_debug_logging_controls_info_messages(unzipdir: Path, md: ModelDescription) -> None:
    s = Slave(unzipdir, md, logging_on=False)
    try:
        s.fmu.setupExperiment(tolerance=1e-6, startTime=0.0)
        assert s.messages == []  # info messages (instantiation, ignored tolerance) only with logging on
        s.fmu.reset()
        s.fmu.setDebugLogging(True, ["logAll"])
        s.fmu.setupExperiment(tolerance=1e-6, startTime=0.0)
        assert any("tolerance" in m and "ignored" in m for _, m in s.messages)
        _refused(s.fmu.setDebugLogging, True, ["logEverything"])
        assert "logEverything" in s.last_error()
    finally:
        s.free()


def test_reset_restores_start_values(slave: Slave, picks: Picks) -> None:
    x = picks.real_in[0]
    slave.init()
    slave.fmu.setReal([x.valueReference], [inside(x, 0.9)])
    slave.fmu.doStep(0.0, 0.1)
    slave.fmu.reset()
    assert slave.real(x.name) == float(x.start)
    slave.init(start=5.0)
    slave.fmu.doStep(5.0, 0.1)


def test_unsupported_functions_report(slave: Slave, picks: Picks) -> None:
    slave.init()
    _refused(slave.fmu.getDirectionalDerivative, [0], [1], [1.0])
    assert "providesDirectionalDerivative" in slave.last_error()
    slave.fmu.reset()
    slave.init()
    assert slave.fmu.getBooleanStatus(fmi2Terminated) is False
    assert slave.fmu.getRealStatus(fmi2LastSuccessfulTime) == 0.0
    with pytest.raises(FMICallException) as info:
        slave.fmu.getStatus(fmi2DoStepStatus)
    assert info.value.status == fmi2Discard  # not applicable; the instance stays usable
    assert "fmi2DoStepStatus" in slave.messages[-1][1]
    slave.fmu.doStep(0.0, 0.1)
    _refused(slave.fmu.setRealInputDerivatives, [picks.real_in[0].valueReference], [1], [0.0])
    assert "canInterpolateInputs" in slave.last_error()


# --------------------------------------------------------------------------------------------------------
# sanitizers

def test_uri_helpers_under_sanitizers(empty_fmu: Path, tmp_path: Path) -> None:
    exe = tmp_path / "test_uri"
    subprocess.run(["gcc", *SAN_FLAGS, f"-I{ROOT / 'fmu/empty'}", f"-I{ROOT / 'fmu/src'}", f"-I{GEN}",
                    f"-I{C_CODE}", str(ROOT / "tests/c/test_uri.c"), str(ROOT / "fmu/src/fmi2_shim.c"),
                    str(ROOT / "fmu/empty/model.c"), str(GEN / "kc_variables.c"), "-lm", "-o", str(exe)],
                   check=True)
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1", UBSAN_OPTIONS="print_stacktrace=1")
    result = subprocess.run([str(exe)], capture_output=True, text=True, env=env, check=False)
    assert result.returncode == 0, result.stdout + result.stderr
    assert " 0 failed" in result.stdout


def test_sanitized_instantiate_free_cycles(tmp_path: Path) -> None:
    """1000 cycles of instantiate/initialize/step/state/errors/free of the ASan+UBSan build, leak check on."""
    _build("--variant", "empty", "--sanitize")
    unzipped = tmp_path / "asan fmu"
    extract(str(EMPTY_ASAN_FMU), str(unzipped))
    exe = tmp_path / "fmu_cycles"
    subprocess.run(["gcc", *SAN_FLAGS, f"-I{GEN}", f"-I{C_CODE}", str(ROOT / "tests/c/fmu_cycles.c"),
                    str(GEN / "kc_variables.c"), "-ldl", "-lm", "-o", str(exe)], check=True)
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:halt_on_error=1", UBSAN_OPTIONS="print_stacktrace=1")
    env.pop("LD_PRELOAD", None)
    result = subprocess.run([str(exe), str(unzipped / "binaries/linux64/VirtualKCRig.so"),
                             (unzipped / "resources").as_uri(), "1000"],
                            capture_output=True, text=True, env=env, check=False, timeout=600)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "1000 cycles passed, 0 failed" in result.stdout
    assert "ERROR: AddressSanitizer" not in result.stderr and "runtime error" not in result.stderr
