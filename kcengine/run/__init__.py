"""Stage 3, runs: the rig that runs a schedule on the FMU and records a result."""
