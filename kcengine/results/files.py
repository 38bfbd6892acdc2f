"""Result files: one ``save(result, path)`` / ``load(path)`` for every format, chosen by extension.

========  ==============================================================  ======================
suffix    format                                                          writer / reader
========  ==============================================================  ======================
``.xml``  kcrig XML (documented schema, repr-exact floats)                :mod:`kcengine.results.formats.xml`
``.csv``  CSV with a names row and a units row                            :mod:`kcengine.results.formats.csv`
``.mat``  MATLAB v5 (one variable per channel, named by its rig name)     :mod:`kcengine.results.formats.mat`
``.mf4``  ASAM MDF 4.10 (one channel group, time as master)               :mod:`kcengine.results.formats.mdf`
========  ==============================================================  ======================

The layouts are described in ``docs/result-files.md``. Every writer writes atomically (see
:func:`kcengine.results.formats.common.atomic_path`).
"""

from __future__ import annotations

import os
from pathlib import Path

from .formats.common import FORMATS, ResultFileError, check_readable
from .formats.csv import read_csv, write_csv
from .formats.mat import read_mat, write_mat
from .formats.mdf import read_mdf, write_mdf
from .formats.xml import read_xml, write_xml
from .result import KCResult

__all__ = ["FORMATS", "ResultFileError", "load", "save"]


def _suffix(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise ResultFileError(
            path,
            "a file name ending in " + ", ".join(FORMATS),
            repr(path.suffix) if path.suffix else "no suffix",
        )
    return suffix


def save(result: KCResult, path: str | os.PathLike[str]) -> Path:
    """Write ``result`` in the format given by the suffix of ``path`` (see :data:`FORMATS`).

    Returns the path written. Parent folders are created; the write is atomic.
    """
    path = Path(path)
    suffix = _suffix(path)
    if suffix == ".xml":
        return write_xml(result, path)
    if suffix == ".mat":
        return write_mat(result, path)
    if suffix == ".mf4":
        return write_mdf(result, path)
    return write_csv(result, path)


def load(path: str | os.PathLike[str]) -> KCResult:
    """Read a result file written by :func:`save` (format by suffix, see :data:`FORMATS`)."""
    path = Path(path)
    suffix = _suffix(path)
    if suffix == ".xml":
        return read_xml(path)
    if suffix == ".mat":
        return read_mat(path)
    if suffix == ".mf4":
        return read_mdf(path)
    check_readable(path)
    try:
        return read_csv(path)
    except ResultFileError:
        raise
    except (ValueError, IndexError, KeyError, UnicodeDecodeError) as exc:
        raise ResultFileError(path, "a kcrig CSV result (written by write_csv)", str(exc)) from None
