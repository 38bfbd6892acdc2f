"""Each FMU instance keeps its own log: two rigs in two threads of one process, and a plain FMPy user
of the same FMU beside them (which routes through FMPy's process-wide logger proxy), each get their
own messages and nobody else's."""

from __future__ import annotations

import json
import threading
from ctypes import byref
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.logging import addLoggerProxy

from kcengine import VirtualKCTestRig
from kcengine.errors import FmuError
from kcengine.fmi_io import fmi_call
from kcengine.plan.standard import setup_schedule
from tests.conftest import FMU_PATH, require_built
from tests.fmu_harness import logging_callbacks

VEHICLE = Path(__file__).resolve().parents[1] / "vehicles" / "compact_car.json"
BUILD = ".venv/bin/python fmu/build.py"

# FMPy's native proxy keeps a bare pointer to the Python logger registered last: the plain user's
# callbacks must outlive this module's tests, or a later FMPy user of the proxy calls freed memory.
_KEEP_ALIVE: list[object] = []


def _vehicle(tmp_path: Path, name: str) -> Path:
    data = json.loads(VEHICLE.read_text(encoding="utf-8"))
    data["name"] = name
    path = tmp_path / f"{name.split()[1]}.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


class PlainFmpyUser:
    """Our FMU instantiated as any FMPy user would: its own logger behind FMPy's logger proxy."""

    def __init__(self, fmu_path: Path) -> None:
        self.messages: list[str] = []
        self.dir = extract(str(fmu_path))
        md = read_model_description(str(fmu_path))
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=self.dir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName="plain")
        callbacks = logging_callbacks(self.messages)
        addLoggerProxy(byref(callbacks))  # what FMU2Slave.instantiate does with its default logger
        _KEEP_ALIVE.append(callbacks)
        self.fmu.instantiate(callbacks=callbacks, loggingOn=True)

    def close(self) -> None:
        self.fmu.freeInstance()
        self.fmu.freeLibrary()


def test_two_rigs_in_two_threads_and_a_plain_fmpy_user_each_keep_their_own_log(tmp_path):
    fmu_path = require_built(FMU_PATH, BUILD)
    plain = PlainFmpyUser(fmu_path)  # instantiated first: its logger is FMPy's process-wide one now
    names = {"A": "car A 100% pure", "B": "car B 50% off"}
    bad_vr = {"A": 910001, "B": 920002}
    logs: dict[str, list[str]] = {}
    errors: dict[str, list[str]] = {}
    failures: list[BaseException] = []
    barrier = threading.Barrier(2)

    def work(key: str) -> None:
        try:
            with VirtualKCTestRig(fmu_path, vehicle=_vehicle(tmp_path, names[key]), logging=True) as rig:
                barrier.wait(timeout=60)  # both instances exist and run at the same time
                for duration in (0.2, 0.3, 0.4):  # three set-ups, each settled (none is reused)
                    rig.run(setup_schedule(100.0, duration))
                fmu = rig._fmu
                fmu.reset()  # out of the terminated state, where setting a variable is legal
                with pytest.raises(FmuError) as info:  # an error of this instance only
                    fmi_call(rig.log, "fmi2SetReal", fmu.setReal, [bad_vr[key]], [0.0])
                errors[key] = info.value.messages
                logs[key] = list(rig.log.lines)
        except BaseException as exc:  # noqa: BLE001 -- reported by the main thread
            failures.append(exc)

    threads = [threading.Thread(target=work, args=(key,)) for key in names]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=300)
    try:
        with pytest.raises(FMICallException):  # the plain user's own error, after the rigs have run
            plain.fmu.setReal([930003], [0.0])
    finally:
        plain.close()
    assert not failures, failures

    for key, other in (("A", "B"), ("B", "A")):
        text = "\n".join(logs[key])
        # '%' arrives as written: the shim doubles it, the callback undoes that
        assert f"vehicle '{names[key]}' settled" in text, text
        assert text.count("settled:") == 3
        assert any(f"= {bad_vr[key]} is not a Real value reference" in line for line in errors[key])
        assert names[other] not in text and str(bad_vr[other]) not in text
        assert "930003" not in text and "plain" not in text
    assert any("= 930003 is not a Real value reference" in m for m in plain.messages), plain.messages
    assert not any(names["A"] in m or names["B"] in m or "910001" in m or "920002" in m for m in plain.messages)
