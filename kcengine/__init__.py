"""kcengine: the Python engine of kcrig, a virtual kinematics & compliance (K&C) test rig.

Runs K&C test schedules on the VirtualKCRig FMU (FMI 2.0 co-simulation) and returns results as
numbered channels in engineering units::

    from kcengine import VirtualKCTestRig
    from kcengine.plan.standard import bounce_schedule
    from kcengine.analysis.metrics import bounce_metrics

    with VirtualKCTestRig() as rig:
        result = rig.run(bounce_schedule())
        lateral = rig.run(CreateKCTest("1.1"))   # a row of workbooks/KC_TestSpec.xlsx
    toe = result.get_channel("FL toe")          # deg, also get_channel(4) or "FrontLHwheeltoeindeg"
    print(bounce_metrics(result))
"""

import logging as _logging
from importlib import import_module as _import_module
from typing import TYPE_CHECKING as _TYPE_CHECKING

_logging.getLogger(__name__).addHandler(_logging.NullHandler())  # the application decides what is shown

# Names resolved on first use (PEP 562), so that ``import kcengine`` and ``kcrig --help`` stay cheap:
# the rig pulls in FMPy, the workbook reader openpyxl, and so on. ``from kcengine import X`` works as
# before. Name -> the module that defines it.
_LAZY = {
    "CHANNELS": ".channels",
    "Channel": ".channels",
    "channel_table": ".channels",
    "ChannelError": ".errors",
    "FmuError": ".errors",
    "KcrigError": ".errors",
    "ScheduleError": ".errors",
    "VehicleFileError": ".errors",
    "Schedule": ".plan.schedule",
    "Segment": ".plan.schedule",
    "KCResult": ".results.result",
    "VirtualKCTestRig": ".run",
    "check_assembly": ".run",
    "run_sequence": ".run",
    "run_test": ".run",
    "CreateKCTest": ".spec",
    "KCTest": ".spec",
    "TestSpecError": ".spec",
    "list_tests": ".spec",
    "Vehicle": ".vehicle",
    "load_vehicle": ".vehicle",
}

if _TYPE_CHECKING:
    from .channels import CHANNELS, Channel, channel_table
    from .errors import ChannelError, FmuError, KcrigError, ScheduleError, VehicleFileError
    from .plan.schedule import Schedule, Segment
    from .results.result import KCResult
    from .run import VirtualKCTestRig, check_assembly, run_sequence, run_test
    from .spec import CreateKCTest, KCTest, TestSpecError, list_tests
    from .vehicle import Vehicle, load_vehicle


def __getattr__(name: str) -> object:
    """The public names of :data:`__all__`, imported from their module on first use."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(_import_module(module, __name__), name)
    globals()[name] = value  # once found, an ordinary attribute
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "CHANNELS",
    "Channel",
    "ChannelError",
    "CreateKCTest",
    "FmuError",
    "KCResult",
    "KCTest",
    "KcrigError",
    "Schedule",
    "ScheduleError",
    "Segment",
    "TestSpecError",
    "Vehicle",
    "VehicleFileError",
    "VirtualKCTestRig",
    "channel_table",
    "check_assembly",
    "list_tests",
    "load_vehicle",
    "run_sequence",
    "run_test",
]
