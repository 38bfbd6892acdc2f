"""A measurement from a physical rig, as kcrig channels: :func:`read_measurement` and :class:`Measurement`.

The file is read by its format (:mod:`kcengine.correlation.readers`: CSV, MATLAB, MDF4; kcrig's own
XML/CSV/MAT/MF4 result files through :mod:`kcengine.results.files`, mapped as they are), its channels
are put through a channel map (:mod:`kcengine.correlation.channel_map`: names, units, signs and
offsets), and the result is a :class:`~kcengine.results.result.KCResult` in kcrig's channels and
units on the file's own time base: its start, rate and loop count stay as measured (aligning it with
a simulation by the excitation is :mod:`kcengine.correlation.align`'s job).

Set-up values: a channel whose file gives the value it read at set-up (the second field of an SPMM
.mat struct) is taken as the rig measured it, absolute; a kcrig channel that reads 0 at set-up
(``relative_to_setup``: wheel-centre displacements, wheel travel, table pose) then has that value
subtracted, and a channel with a set-up offset in kcrig (wheel-centre x/y/z, pad Fz) gets it as its
set-up offset, as a rig run's result has them. A file channel mapped onto one of kcrig's set-up value
channels (23-26 of each corner) gives the set-up offset of the channel it belongs to as well.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from numbers import Integral
from pathlib import Path
from typing import Any

import numpy as np

from ..channels import CHANNELS, Channel
from ..paths import file_sha256
from ..results.result import KCResult
from .channel_map import IGNORE, TIME, ChannelMap, MapEntry, load_channel_map, spmm_channel_map
from .readers import MeasurementFileError, RawChannel, RawFile, read_csv_file, read_mat_file, read_mdf_file
from .units import Unit, UnitError, parse_unit

__all__ = ["FORMATS", "Measurement", "MeasurementFileError", "read_measurement"]

FORMATS = {".csv": "csv", ".txt": "csv", ".mat": "mat", ".mf4": "mdf4", ".mdf": "mdf4", ".xml": "xml"}
"""File suffix -> format; ``format=`` takes these names (and ``mdf``, ``mf4`` for mdf4)."""
_FORMAT_NAMES = {"csv": "csv", "mat": "mat", "mdf4": "mdf4", "mdf": "mdf4", "mf4": "mdf4", "xml": "xml"}
_TIME_NAME = "time"


def _entry(cmap: ChannelMap, name: str) -> MapEntry | None:
    """The map's row for a file channel; a channel named ``time`` is the time base of a map without
    a time row (row 0: not from the map)."""
    entry = cmap.find(name)
    if entry is None and name.strip().casefold() == _TIME_NAME and not cmap.time_entries:
        return MapEntry(name, "", TIME, None, 1.0, 0.0, "taken by its name: the map has no time row", 0)
    return entry


@dataclass(frozen=True)
class Measurement:
    """A measurement file read into kcrig channels.

    ``result`` holds the channels in kcrig's units on the file's time base (its metadata names the
    file, checksum, format and map); ``format`` is ``csv``, ``mat``, ``mdf4`` or, for kcrig's own
    result files, ``kcrig xml``, ``kcrig csv``, ``kcrig mat``, ``kcrig mdf4`` (then ``channel_map``
    is None: the file's channels are kcrig's). ``unmapped`` lists the file's channels the map does
    not know, ``missing`` the kcrig channels the map names that the file lacks, ``ignored`` the
    file's channels the map marks ``ignore``; none of them is guessed at. ``sample_rate`` (Hz) is
    steps over span on a uniform grid, else one over the median step; ``samples_per_loop`` is set
    when the sampling is per loop, ``loops`` is then the file's samples over it. ``setup_values`` holds, by kcrig channel name, the set-up values the file gave (kcrig
    units); ``resampled`` the channels put onto the time base of the others (MDF4 groups at another
    rate, by linear interpolation).
    """

    result: KCResult
    source: Path
    sha256: str
    format: str
    channel_map: ChannelMap | None
    unmapped: tuple[str, ...] = ()
    missing: tuple[Channel, ...] = ()
    ignored: tuple[str, ...] = ()
    sample_rate: float = math.nan
    samples_per_loop: int | None = None
    loops: float | None = None
    setup_values: Mapping[str, float] = field(default_factory=dict)
    resampled: tuple[str, ...] = ()

    @property
    def kcrig_file(self) -> bool:
        """True for one of kcrig's own result files (read as it is, without a map)."""
        return self.format.startswith("kcrig")

    def summary(self) -> str:
        """A few lines for people: the file, its sampling, the channels mapped, unmapped and missing."""
        r = self.result
        span = f"{r.time[0]:.6g}..{r.time[-1]:.6g} s" if len(r) else "no samples"
        lines = [
            f"measurement {self.source} ({self.format}, sha256 {self.sha256[:12]}...): {len(r)} samples, "
            f"{span}, {self.sample_rate:.6g} Hz"
            + (f", {self.loops:.6g} loops of {self.samples_per_loop}" if self.samples_per_loop else ""),
            f"  {len(r.channels)} kcrig channels"
            + (f" through the map {self.channel_map.label}" if self.channel_map is not None else ""),
        ]
        if self.unmapped:
            lines.append(f"  not in the map ({len(self.unmapped)}): " + ", ".join(self.unmapped))
        if self.missing:
            lines.append(
                f"  missing from the file ({len(self.missing)}): "
                + ", ".join(f"{ch.number} {ch.name}" for ch in self.missing)
            )
        if self.resampled:
            lines.append("  resampled onto the common time base: " + ", ".join(self.resampled))
        return "\n".join(lines)


# ---------------------------------------------------------------------------------------------- entry
def read_measurement(
    path: str | os.PathLike[str],
    channel_map: ChannelMap | str | os.PathLike[str] | None = None,
    *,
    format: str | None = None,
    sample_rate: float | None = None,
    samples_per_loop: int | None = None,
    loop_time: float | None = None,
) -> Measurement:
    """Read a measurement file into kcrig channels.

    Args:
        path: the file (CSV, MATLAB .mat, ASAM MDF4, or a kcrig result file of any format).
        channel_map: a :class:`ChannelMap`, a map CSV, or a workbook whose ``Channel map`` sheet
            holds one; None: ``workbooks/channel_map_spmm.csv`` (SPMM-style names). Not used for
            kcrig's own result files, whose channels are kcrig's.
        format: ``csv``, ``mat``, ``mdf4`` or ``xml`` when the suffix does not say.
        sample_rate: Hz, for a file without a time channel (or ``samples_per_loop`` with ``loop_time``).
        samples_per_loop: the samples of one excitation loop when the rig samples per loop (SPMM:
            1024); gives ``Measurement.loops``.
        loop_time: s, the loop's duration, for a file without a time channel sampled per loop.

    Raises :class:`MeasurementFileError`, :class:`~kcengine.correlation.units.UnitError` or
    :class:`~kcengine.correlation.channel_map.ChannelMapError`, each naming the file, channel, row
    or column at fault.
    """
    path = Path(path)
    kind = _format_of(path, format)
    if not path.is_file():
        raise MeasurementFileError(path, "", "an existing file", "a folder" if path.is_dir() else "no such file")
    sampling = _Sampling.checked(path, sample_rate, samples_per_loop, loop_time)
    digest = file_sha256(path)
    if kind == "xml":
        return _kcrig_measurement(path, digest, "kcrig xml", sampling)
    if kind == "csv" and _starts_with(path, b"#kcrig result"):
        return _kcrig_measurement(path, digest, "kcrig csv", sampling)
    if kind == "mat" and _is_kcrig_mat(path):
        return _kcrig_measurement(path, digest, "kcrig mat", sampling)

    cmap = load_channel_map(channel_map) if channel_map is not None else spmm_channel_map()

    def wanted(name: str) -> bool:
        entry = _entry(cmap, name)
        return entry is not None and entry.role != IGNORE

    if kind == "mdf4":
        raw = _read_mdf(path, wanted)
        if raw is None:
            return _kcrig_measurement(path, digest, "kcrig mdf4", sampling)
    elif kind == "mat":
        raw = read_mat_file(path, wanted)
    else:
        raw = read_csv_file(path, wanted)
    return _mapped(raw, cmap, digest, sampling)


def _format_of(path: Path, format: str | None) -> str:
    if format is not None:
        kind = _FORMAT_NAMES.get(str(format).lower().lstrip("."))
        if kind is None:
            raise MeasurementFileError(path, "format", "one of " + ", ".join(sorted(set(_FORMAT_NAMES))), repr(format))
        return kind
    kind = FORMATS.get(path.suffix.lower())
    if kind is None:
        raise MeasurementFileError(
            path,
            "",
            "a file name ending in " + ", ".join(FORMATS) + " (or format=...)",
            repr(path.suffix) if path.suffix else "no suffix",
        )
    return kind


def _starts_with(path: Path, head: bytes) -> bool:
    with path.open("rb") as f:
        start = f.read(len(head) + 3)
    return start.removeprefix(b"\xef\xbb\xbf").startswith(head)


def _is_kcrig_mat(path: Path) -> bool:
    from scipy.io import whosmat

    from ..results.formats.mat import HEADER_VAR

    try:
        return any(name == HEADER_VAR for name, _, _ in whosmat(path))
    except Exception:  # noqa: BLE001 -- v7.3, damaged or foreign bytes: the MATLAB reader says which
        return False


def _read_mdf(path: Path, wanted: Any) -> RawFile | None:
    """The file's channels, or None when it is a kcrig result MDF4 (its header says so)."""
    from asammdf import MDF

    from ..results.formats.common import FORMAT_NAME

    try:
        mdf = MDF(path)
    except Exception as exc:  # asammdf raises MdfException or plain errors from its block parsers
        raise MeasurementFileError(path, "", "an ASAM MDF4 file", f"a file asammdf rejects: {exc}") from None
    try:
        comment = mdf.header.comment or ""
        if 'name="kcrig_format"' in comment and FORMAT_NAME in comment:
            return None
        return read_mdf_file(path, wanted, mdf)
    finally:
        mdf.close()


# ---------------------------------------------------------------------------------------------- sampling
@dataclass(frozen=True)
class _Sampling:
    """What the caller said about the sampling (all optional)."""

    sample_rate: float | None
    samples_per_loop: int | None
    loop_time: float | None

    @classmethod
    def checked(
        cls, path: Path, rate: float | None, per_loop: int | None, loop_time: float | None
    ) -> _Sampling:
        for name, value in (("sample_rate", rate), ("loop_time", loop_time)):
            if value is not None and (
                isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 < value < math.inf
            ):
                raise MeasurementFileError(path, name, "a finite number > 0", repr(value))
        if per_loop is not None and (
            isinstance(per_loop, bool) or not isinstance(per_loop, Integral) or per_loop < 1
        ):
            raise MeasurementFileError(path, "samples_per_loop", "a whole number >= 1", repr(per_loop))
        if loop_time is not None and per_loop is None:
            raise MeasurementFileError(path, "loop_time", "samples_per_loop given with it", "loop_time alone")
        if (
            rate is not None
            and loop_time is not None
            and per_loop is not None
            and not math.isclose(per_loop / loop_time, rate, rel_tol=1e-9)
        ):
            raise MeasurementFileError(
                path,
                "sample_rate",
                f"samples_per_loop / loop_time = {per_loop / loop_time:.9g} Hz (or leave one out)",
                f"{rate:.9g} Hz",
            )
        return cls(
            float(rate) if rate is not None else None,
            int(per_loop) if per_loop is not None else None,
            float(loop_time) if loop_time is not None else None,
        )

    @property
    def rate(self) -> float | None:
        """The rate the caller gave, directly or as samples per loop over the loop time."""
        if self.sample_rate is not None:
            return self.sample_rate
        if self.samples_per_loop is not None and self.loop_time is not None:
            return self.samples_per_loop / self.loop_time
        return None


def _time_steps(path: Path, time: np.ndarray, where: str) -> float:
    """The sample rate of a time base (steps over span on a uniform grid, else one over the median
    step), checked to be finite and to rise strictly."""
    if time.size and not np.all(np.isfinite(time)):
        bad = int(np.flatnonzero(~np.isfinite(time))[0])
        raise MeasurementFileError(path, where, "finite times", f"{time[bad]!r} at sample {bad + 1}")
    steps = np.diff(time)
    if steps.size and not np.all(steps > 0):
        bad = int(np.flatnonzero(~(steps > 0))[0])
        raise MeasurementFileError(
            path, where, "times that rise from sample to sample",
            f"{time[bad]!r} s then {time[bad + 1]!r} s at samples {bad + 1} and {bad + 2}",
        )
    if not steps.size:
        return math.nan
    median = float(np.median(steps))
    if np.all(np.abs(steps - median) <= 1e-6 * median):  # a uniform grid: its span says it exactly
        return (time.size - 1) / float(time[-1] - time[0])
    return 1.0 / median


def _sampling_metadata(rate: float, sampling: _Sampling, n: int) -> tuple[dict[str, Any], float | None]:
    spl = sampling.samples_per_loop
    loops = n / spl if spl else None
    meta = {
        "sample_rate": rate,
        "sampling": "per loop" if spl else "rate",
        "samples_per_loop": spl,
        "loop_time": (spl / rate if spl and math.isfinite(rate) else None),
    }
    return meta, loops


# ---------------------------------------------------------------------------------------------- kcrig's own
def _kcrig_measurement(path: Path, digest: str, kind: str, sampling: _Sampling) -> Measurement:
    from ..results.files import load
    from ..results.formats.xml import read_xml

    if sampling.sample_rate is not None or sampling.loop_time is not None:
        raise MeasurementFileError(
            path, "sample_rate", "no sample rate or loop time (a kcrig result file has its time channel)",
            "one given",
        )
    result = read_xml(path) if kind == "kcrig xml" else load(path)
    result.metadata.update(measurement_file=str(path), measurement_sha256=digest, measurement_format=kind)
    rate = _time_steps(path, np.asarray(result.time), "time")
    spl = sampling.samples_per_loop or result.metadata.get("samples_per_loop") or None
    return Measurement(
        result=result,
        source=path,
        sha256=digest,
        format=kind,
        channel_map=None,
        sample_rate=rate,
        samples_per_loop=int(spl) if spl else None,
        loops=len(result) / int(spl) if spl else None,
    )


# ---------------------------------------------------------------------------------------------- mapping
@lru_cache(maxsize=1)
def _setup_owners() -> dict[int, Channel]:
    """Set-up value channel number -> the channel whose set-up offset it holds (23 -> 1, FL wheel
    centre x), from the channel table's ``setup_variable`` column."""
    by_variable = {ch.fmu_variable: ch for ch in CHANNELS}
    return {by_variable[ch.setup_variable].number: ch for ch in CHANNELS if ch.setup_variable in by_variable}


def _unit_of(path: Path, entry: MapEntry, raw: RawChannel, cmap: ChannelMap) -> Unit:
    """The unit of a file channel's values: the file's when it gives one (the map's must then be of
    the same kind), else the map's."""
    where = f"channel map {cmap.label} row {entry.row}" if entry.row else f"channel map {cmap.label}, no time row"
    source = str(path)
    if raw.unit is None and not entry.measured_unit:
        raise UnitError(
            "", raw.name, f"a unit: the file gives none, so the map ({where}) must", "a blank measured_unit", source
        )
    if raw.unit is None:
        return parse_unit(entry.measured_unit, raw.name, source)
    file_unit = parse_unit(raw.unit, raw.name, source)
    if entry.measured_unit and parse_unit(entry.measured_unit, raw.name, source).dimension != file_unit.dimension:
        raise UnitError(
            raw.unit,
            raw.name,
            f"a unit of the kind the map gives ({where}: {entry.measured_unit!r}, "
            f"{parse_unit(entry.measured_unit).kind})",
            f"{raw.unit!r} in the file, a unit of {file_unit.kind}",
            source,
        )
    return file_unit


def _pairs(raw: RawFile, cmap: ChannelMap) -> tuple[dict[str, list[tuple[MapEntry, RawChannel]]], list[str], list[str]]:
    """File channels by kcrig target (channel name or 'time'), with the unmapped and ignored names."""
    targets: dict[str, list[tuple[MapEntry, RawChannel]]] = {}
    unmapped: list[str] = []
    ignored: list[str] = []
    for channel in raw.channels:
        entry = _entry(cmap, channel.name)
        if entry is None:
            unmapped.append(channel.name)
        elif entry.role == IGNORE:
            ignored.append(channel.name)
        else:
            key = entry.channel.name if entry.channel is not None else TIME
            targets.setdefault(key, []).append((entry, channel))
    for key, found in targets.items():
        if len(found) > 1:
            (e1, c1), (e2, c2) = found[:2]
            raise MeasurementFileError(
                raw.path,
                f"{c2.where}",
                f"one file channel for kcrig {e1.target if key != TIME else 'time'}",
                f"{c1.name!r} ({c1.where}, map row {e1.row}) and {c2.name!r} ({c2.where}, map row {e2.row})",
            )
    return targets, unmapped, ignored


def _time_of(
    raw: RawFile, targets: dict[str, list[tuple[MapEntry, RawChannel]]], cmap: ChannelMap, sampling: _Sampling, n: int
) -> tuple[np.ndarray, str]:
    """The time base (s) and where it came from: the file's (an MDF4 master, the map's time row or a
    channel named time), else the sampling the caller gave; the caller gives none with a file's."""
    path = raw.path
    time: np.ndarray | None = None
    if raw.time_bases:
        time, where = raw.time_bases[int(np.argmax([t.size for t in raw.time_bases]))], "the master channel"
    elif TIME in targets:
        entry, column = targets.pop(TIME)[0]
        time, where = entry.convert(_samples(raw, column), _unit_of(path, entry, column, cmap)), column.where
    if time is not None:
        if sampling.sample_rate is not None or sampling.loop_time is not None:
            raise MeasurementFileError(
                path, "sample_rate", f"none: the file has its time base ({where})", "a sample rate or loop time"
            )
        return time, where
    rate = sampling.rate
    if rate is None:
        names = ", ".join(e.measured_name for e in cmap.time_entries) or _TIME_NAME
        raise MeasurementFileError(
            path,
            "",
            f"a time channel ({names}) or the sampling: sample_rate=..., or samples_per_loop=... with loop_time=...",
            "neither",
        )
    return np.arange(n) / rate, f"{rate:g} Hz as given"


def _samples(raw: RawFile, channel: RawChannel) -> np.ndarray:
    if channel.samples is None:  # the reader was told it was not wanted: a bug, not a user error
        raise RuntimeError(f"{raw.path}: samples of {channel.name!r} were not read")
    return channel.samples


def _mapped(raw: RawFile, cmap: ChannelMap, digest: str, sampling: _Sampling) -> Measurement:
    path = raw.path
    targets, unmapped, ignored = _pairs(raw, cmap)
    if not any(key != TIME for key in targets):
        names = [c.name for c in raw.channels]
        raise MeasurementFileError(
            path,
            "",
            f"channels the channel map {cmap.label} knows (is it the map for this rig?)",
            f"none of the file's {len(names)} channels in it"
            + (f": {', '.join(names[:8])}{', ...' if len(names) > 8 else ''}" if names else ""),
        )
    lengths = {c.samples.size for found in targets.values() for _, c in found if c.samples is not None}
    n = max(lengths) if lengths else 0
    time, time_from = _time_of(raw, targets, cmap, sampling, n)
    rate = _time_steps(path, time, time_from)

    owners = _setup_owners()
    values: dict[int, np.ndarray] = {}
    setup_offsets: dict[int, float] = {}
    setup_values: dict[str, float] = {}
    resampled: list[str] = []
    for found in targets.values():
        entry, column = found[0]
        channel = entry.channel
        if channel is None:  # a second time row: _pairs let it through only for the time key
            continue
        samples = _samples(raw, column)
        if column.time_base is not None and raw.time_bases[column.time_base] is not time:
            own = raw.time_bases[column.time_base]
            samples = np.interp(time, own, samples, left=math.nan, right=math.nan)
            resampled.append(column.name)
        elif samples.size != time.size:
            raise MeasurementFileError(
                path, f"{column.where} ({column.name!r})", f"{time.size} samples, as the time base ({time_from})",
                f"{samples.size}",
            )
        unit = _unit_of(path, entry, column, cmap)
        kc = entry.convert(samples, unit)
        if column.setup_value is not None:
            at_setup = float(entry.convert(np.array([column.setup_value]), unit)[0])
            setup_values[channel.name] = at_setup
            if channel.relative_to_setup:
                kc = kc - at_setup
            if channel.setup_variable:
                setup_offsets[channel.number] = at_setup
        values[channel.number] = kc
    for number, kc in values.items():
        owner = owners.get(number)
        if owner is not None and owner.number in values and owner.number not in setup_offsets:
            finite = kc[np.isfinite(kc)]
            if finite.size:
                setup_offsets[owner.number] = float(finite[-1])  # set after the set-up: the last is settled

    missing = tuple(ch for ch in cmap.channels if ch.number not in values)
    meta, loops = _sampling_metadata(rate, sampling, time.size)
    metadata: dict[str, Any] = {
        "measurement_file": str(path),
        "measurement_sha256": digest,
        "measurement_format": raw.format,
        "channel_map": cmap.label,
        **meta,
        "start_time": float(time[0]) if time.size else None,
        "stop_time": float(time[-1]) if time.size else None,
        "unmapped": list(unmapped),
        "missing": [ch.number for ch in missing],
    }
    result = KCResult.from_channels(
        time,
        values,
        setup_offsets=setup_offsets,
        metadata=metadata,
    )
    return Measurement(
        result=result,
        source=path,
        sha256=digest,
        format=raw.format,
        channel_map=cmap,
        unmapped=tuple(unmapped),
        missing=missing,
        ignored=tuple(ignored),
        sample_rate=rate,
        samples_per_loop=sampling.samples_per_loop,
        loops=loops,
        setup_values=setup_values,
        resampled=tuple(resampled),
    )
