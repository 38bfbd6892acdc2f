"""Stage 3, runs: the rig that runs a schedule or a test plan on the FMU and records a result
(:mod:`.rig`), and the FMU's check that a vehicle assembles (:mod:`.assembly`)."""

from .assembly import check_assembly
from .rig import VirtualKCTestRig, measured_setup_values, run_sequence, run_test

__all__ = ["VirtualKCTestRig", "check_assembly", "measured_setup_values", "run_sequence", "run_test"]
