"""The printed K&C report (PDF): :func:`report_test` takes what the report needs from each result
(:func:`compared_test` for a test compared with its measurement), :func:`write_report` writes the
document (:mod:`.pdf`).

The names are loaded when first used, so that registering ``kcrig report`` (:mod:`.command`) keeps
``kcrig --help`` free of numpy and matplotlib.
"""

from __future__ import annotations

from typing import Any

__all__ = ["DrawnLine", "DrawnPlot", "MetricLine", "ReportTest", "compared_test", "report_pages", "report_test",
           "write_report"]

_WHERE = {"report_pages": "pdf", "write_report": "pdf"}


def __getattr__(name: str) -> Any:
    if name not in __all__:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from importlib import import_module

    value = getattr(import_module(f".{_WHERE.get(name, 'content')}", __name__), name)
    globals()[name] = value  # over a submodule of the same name (compare), which the import bound here
    return value
