"""What the result file formats share: the format marker, the header fields every file carries, JSON
encoding of metadata, atomic writes, the channel check against the channel table, and
:class:`ResultFileError`. One ``save(result, path)`` / ``load(path)`` for every format is in
:mod:`kcengine.results.files`.

========  ==============================================================  ======================
suffix    format                                                          writer / reader
========  ==============================================================  ======================
``.xml``  kcrig XML (documented schema, repr-exact floats)                :mod:`kcengine.results.formats.xml`
``.csv``  CSV with a names row and a units row                            ``KCResult.to_csv``
``.mat``  MATLAB v5 (one variable per channel, named by its rig name)     :mod:`kcengine.results.formats.mat`
``.mf4``  ASAM MDF 4.10 (one channel group, time as master)               :mod:`kcengine.results.formats.mdf`
========  ==============================================================  ======================

The layouts are described in ``docs/result-files.md``. Every writer writes atomically: the file is
written under a temporary name in the target folder and moved over the target with
:func:`os.replace` only once complete, so a failure never leaves a half-written file (an existing
file of the same name stays as it was).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import secrets
from collections.abc import Iterator, Sequence
from importlib import metadata as _metadata
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ...channels import CHANNELS, Channel
from ...errors import ChannelError, KcrigError

if TYPE_CHECKING:
    from ..result import KCResult

__all__ = ["FORMATS", "ResultFileError"]

FORMAT_NAME = "kcrig result"
"""The marker every kcrig result file carries (XML root attribute, MAT header field, MDF header)."""

FORMAT_VERSION = "1"
"""Version of the layouts in docs/result-files.md; readers accept this version only."""

FORMATS: dict[str, str] = {
    ".xml": "kcrig XML",
    ".csv": "CSV (names row, units row)",
    ".mat": "MATLAB .mat (v5)",
    ".mf4": "ASAM MDF4",
}
"""File suffix -> format, for :func:`save` and :func:`load`."""

HEADER_FIELDS: tuple[str, ...] = (
    "vehicle",
    "test_name",
    "test_number",
    "date",
    "software",
    "software_version",
    "fmu_version",
    "fmu_guid",
    "sample_rate",
)
"""The header every file carries (summary for people and other tools; the metadata is complete)."""


class ResultFileError(KcrigError, ValueError):
    """A file that cannot be read as a kcrig result, or a result that cannot be written as asked.

    Fields: ``path`` (the file), ``expected`` and ``got`` (plain-text descriptions). The message
    reads ``result file '<path>': expected <expected>, got <got>``.
    """

    _fields = ("path", "expected", "got")

    def __init__(self, path: str | os.PathLike[str], expected: str, got: str) -> None:
        self.path = str(path)
        self.expected = expected
        self.got = got
        super().__init__(self._format())

    def _format(self) -> str:
        return f"result file '{self.path}': expected {self.expected}, got {self.got}"

    def __str__(self) -> str:
        return self._format()


# ---------------------------------------------------------------------- atomic writes
@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], suffix: str = "") -> Iterator[Path]:
    """A temporary path next to ``path``; moved onto ``path`` when the block ends without error.

    The temporary file is created empty (mode 0o666 less the umask, as a plain ``open`` would) so
    that writers can open it by name; ``suffix`` is appended to its name for writers that insist
    on one (asammdf changes any other suffix to ``.mf4``). On an exception the temporary file is
    removed and ``path`` is left untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    while True:
        tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp{suffix}")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        os.close(fd)
        break
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def check_readable(path: Path) -> None:
    """A clear error for a path that is not an existing file (before a format library tries)."""
    if not path.exists():
        raise FileNotFoundError(f"result file '{path}' does not exist")
    if not path.is_file():
        raise ResultFileError(path, "a file", "a directory" if path.is_dir() else "not a regular file")


# ---------------------------------------------------------------------- shared content
def software_version() -> str:
    """The installed kcrig version ('unknown' when run from a tree that is not installed)."""
    try:
        return _metadata.version("kcrig")
    except _metadata.PackageNotFoundError:
        return "unknown"


def header_fields(result: KCResult) -> dict[str, Any]:
    """The header of :data:`HEADER_FIELDS`, from the result's metadata (strings; sample rate float).

    ``test_name`` is the metadata's ``test_name`` or else its ``schedule``; ``test_number`` its
    ``test_no`` or ``test_number``; ``software_version`` is the kcrig that writes the file. Absent
    values are ``""`` (``sample_rate``: NaN).
    """
    meta = result.metadata

    def text(*keys: str) -> str:
        for key in keys:
            value = meta.get(key)
            if value is not None and value != "":
                return str(value)
        return ""

    rate = meta.get("sample_rate")
    try:
        sample_rate = float(rate) if rate is not None and rate != "" else math.nan
    except (TypeError, ValueError):
        sample_rate = math.nan
    return {
        "vehicle": result.vehicle_name,
        "test_name": text("test_name", "schedule"),
        "test_number": text("test_no", "test_number"),
        "date": text("date"),
        "software": "kcrig",
        "software_version": software_version(),
        "fmu_version": text("fmu_version"),
        "fmu_guid": text("fmu_guid"),
        "sample_rate": sample_rate,
    }


def _json_default(value: Any) -> Any:
    if hasattr(value, "tolist"):  # numpy scalars and arrays
        return value.tolist()
    if isinstance(value, (set, frozenset)):
        return sorted(value, key=str)
    return str(value)


def to_json(value: Any) -> str:
    """JSON text of ``value`` on one line, ASCII only (floats repr-exact, NaN/Infinity allowed)."""
    return json.dumps(value, ensure_ascii=True, allow_nan=True, default=_json_default)


def from_json(path: Path, text: str, what: str) -> Any:
    """Parse JSON written by :func:`to_json`; a ResultFileError naming ``what`` if it is not."""
    try:
        return json.loads(text)
    except ValueError as exc:
        raise ResultFileError(path, f"{what} as JSON text", f"{text[:60]!r} ({exc})") from None


def repr_float(value: float) -> str:
    """The shortest text that reads back to the same float (``repr``: 'nan', 'inf', '-0.0')."""
    return repr(float(value))


def parse_float(path: Path, text: str, what: str) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        raise ResultFileError(path, f"a number for {what}", repr(text)) from None


def file_channels(path: Path, entries: Sequence[tuple[int, str, str]]) -> list[Channel]:
    """The table's channels for a file's (number, name, unit) list, checked against the table.

    Raises ResultFileError naming the file when a number is not in kcengine/channels.csv, when a
    channel is listed twice, or when the file's name or unit differs from the table's.
    """
    channels: list[Channel] = []
    seen: set[int] = set()
    for number, name, unit in entries:
        try:
            ch = CHANNELS.lookup(number)
        except ChannelError:
            raise ResultFileError(
                path,
                "channel numbers of the kcrig channel table (kcengine/channels.csv)",
                f"channel {number} ({name!r}), which the table does not have",
            ) from None
        if number in seen:
            raise ResultFileError(path, "each channel once", f"channel {number} ({name!r}) twice")
        seen.add(number)
        if ch.name != name:
            raise ResultFileError(
                path, f"channel {number} to be named {ch.name!r} as in the channel table", repr(name)
            )
        if ch.unit != unit:
            raise ResultFileError(
                path, f"channel {number} ({ch.name}) in {ch.unit!r} as in the channel table", repr(unit)
            )
        channels.append(ch)
    return channels
