"""Stage 3, runs: the rig that runs a schedule or a test plan on the FMU and records a result
(:mod:`.rig`), the FMU's check that a vehicle assembles (:mod:`.assembly`), and independent tests in
worker processes (:mod:`.pool`, started by :mod:`.processes`).

The names below are imported on first use (PEP 562), so that :mod:`.processes` starts the workers'
server before numpy and FMPy are imported here (``kcrig run --jobs``)."""

from importlib import import_module as _import_module
from typing import TYPE_CHECKING as _TYPE_CHECKING

_LAZY = {
    "check_assembly": ".assembly",
    "VirtualKCTestRig": ".rig",
    "measured_setup_values": ".rig",
    "run_sequence": ".rig",
    "run_test": ".rig",
}

if _TYPE_CHECKING:
    from .assembly import check_assembly
    from .rig import VirtualKCTestRig, measured_setup_values, run_sequence, run_test

__all__ = ["VirtualKCTestRig", "check_assembly", "measured_setup_values", "run_sequence", "run_test"]


def __getattr__(name: str) -> object:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(_import_module(module, __name__), name)
    globals()[name] = value
    return value
