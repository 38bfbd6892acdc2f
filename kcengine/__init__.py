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

from .channels import CHANNELS, Channel, channel_table
from .errors import ChannelError, FmuError, KcrigError, ScheduleError, VehicleFileError
from .plan.schedule import Schedule, Segment
from .results.result import KCResult
from .run import VirtualKCTestRig, check_assembly, run_sequence, run_test
from .spec import CreateKCTest, KCTest, TestSpecError, list_tests
from .vehicle import Vehicle, load_vehicle

_logging.getLogger(__name__).addHandler(_logging.NullHandler())  # the application decides what is shown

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
