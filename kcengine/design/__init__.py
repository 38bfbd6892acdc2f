"""Design studies on the virtual rig: design parameters and variants of a vehicle (:mod:`.parameters`),
designs of experiments run on the rig with a table of K&C metrics per variant (:mod:`.doe`; on Dask:
:mod:`.dask_runs`), sensitivity (:mod:`.sensitivity`), fitting parameters to measurements or targets (:mod:`.tuning`),
and the
``kcrig doe`` command (:mod:`.command`). The names below are imported on first use (PEP 562), so that
the CLI's parser can import the command's module without numpy."""

from __future__ import annotations

import importlib
from typing import Any

_WHERE = {
    "Design": ".doe", "DesignRun": ".doe", "full_factorial": ".doe", "latin_hypercube": ".doe",
    "run_design": ".doe", "sobol": ".doe", "table_design": ".doe",
    "DesignParameter": ".parameters", "DesignParameterError": ".parameters", "check_parameters": ".parameters", "check_applies": ".parameters",
    "parameter_value": ".parameters", "vehicle_with": ".parameters",
    "one_at_a_time": ".sensitivity", "regression_indices": ".sensitivity", "saltelli": ".sensitivity",
    "sobol_indices": ".sensitivity", "tornado": ".sensitivity", "tornado_figure": ".sensitivity",
    "ChannelFit": ".tuning", "MetricTarget": ".tuning", "TuneResult": ".tuning", "identifiability": ".tuning", "aligned": ".tuning", "check_output": ".tuning",
    "tune": ".tuning",
}

__all__ = sorted(_WHERE)


def __getattr__(name: str) -> Any:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(module, __name__), name)
