"""The result of a rig run: channels by number or name, in engineering units, with set-up offsets,
the run's metadata, the inputs it recorded, and (in memory) the schedule it ran.

The result holds data only: its files are written and read by :mod:`kcengine.results.formats` (one
module per format; :mod:`kcengine.results.files` chooses by suffix), which its ``save_*``/``read_*``
methods call for the operator scripts (``result.save_xml(path)``); its metrics are computed by
:mod:`kcengine.analysis`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from functools import lru_cache
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from ..channels import CHANNELS, Channel, ChannelTable
from ..errors import ChannelError
from ..plan.schedule import Schedule

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["KCResult"]

def _readonly(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


_LAST_TABLE: list[tuple[tuple[Channel, ...], ChannelTable]] = []


def _channel_table(channels: tuple[Channel, ...]) -> ChannelTable:
    """The lookup table of a set of channels, built once: every run of a rig records the same
    channels, and building the table's name maps costs more than a millisecond. Keyed on the
    descriptions too, which channel equality leaves out (two FMU builds may describe alike). The
    very tuple of the result before (a rig passes its own each run) is not even hashed again: its
    channels are frozen, descriptions included."""
    if _LAST_TABLE and _LAST_TABLE[0][0] is channels:
        return _LAST_TABLE[0][1]
    table = _cached_table(channels, tuple(ch.description for ch in channels))
    _LAST_TABLE[:] = [(channels, table)]
    return table


@lru_cache(maxsize=16)
def _cached_table(channels: tuple[Channel, ...], descriptions: tuple[str, ...]) -> ChannelTable:
    return ChannelTable(channels, source="result")


class KCResult:
    """The channels recorded in one run, sampled at ``time``.

    Build one with :meth:`VirtualKCTestRig.run`, :meth:`from_channels` (synthetic data, for
    metrics and tests) or :func:`kcengine.results.files.load`.
    """

    def __init__(
        self,
        time: np.ndarray,
        data: np.ndarray,
        channels: Sequence[Channel],
        setup_offsets: Mapping[str, float] | None = None,
        phases: Mapping[str, tuple[float, float]] | None = None,
        vehicle_name: str = "",
        metadata: Mapping[str, Any] | None = None,
        log: Sequence[str] = (),
        inputs: Mapping[str, np.ndarray] | None = None,
        schedule: Schedule | None = None,
    ) -> None:
        time = np.asarray(time, dtype=float)
        data = np.asarray(data, dtype=float)
        if time.ndim != 1 or data.ndim != 2 or data.shape != (time.size, len(channels)):
            raise ValueError(
                f"KCResult: data must have shape (len(time), len(channels)) = ({time.size}, {len(channels)}), "
                f"got {data.shape}"
            )
        self._time = _readonly(time)
        self._data = _readonly(data)
        self._table = _channel_table(tuple(channels))
        self._column = {ch.number: j for j, ch in enumerate(channels)}
        self._channels = tuple(channels)
        self._setup_offsets = MappingProxyType(dict(setup_offsets or {}))
        self._phases = MappingProxyType({k: (float(a), float(b)) for k, (a, b) in (phases or {}).items()})
        self.vehicle_name = vehicle_name
        self.metadata: dict[str, Any] = dict(metadata or {})
        self.log: tuple[str, ...] = tuple(log)
        self.inputs: Mapping[str, np.ndarray] = MappingProxyType(
            {k: _readonly(np.asarray(v, dtype=float)) for k, v in (inputs or {}).items()}
        )
        self._schedule = schedule

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        """Pickle by the constructor arguments (the mappings are read-only views)."""
        return (
            KCResult,
            (
                np.array(self._time),
                np.array(self._data),
                list(self._channels),
                dict(self._setup_offsets),
                dict(self._phases),
                self.vehicle_name,
                dict(self.metadata),
                list(self.log),
                {k: np.array(v) for k, v in self.inputs.items()},
                self._schedule,
            ),
        )

    # ------------------------------------------------------------------ construction helpers
    @classmethod
    def from_channels(
        cls,
        time: Sequence[float] | np.ndarray,
        values: Mapping[int | str, Sequence[float] | np.ndarray],
        *,
        phases: Mapping[str, tuple[float, float]] | None = None,
        setup_offsets: Mapping[int | str, float] | None = None,
        vehicle_name: str = "",
        metadata: Mapping[str, Any] | None = None,
    ) -> KCResult:
        """A result from arrays given in each channel's unit, keyed by any channel query."""
        time = np.asarray(time, dtype=float)
        channels = [CHANNELS.lookup(q) for q in values]
        data = (
            np.column_stack([np.asarray(values[q], dtype=float) for q in values])
            if values
            else np.empty((time.size, 0))
        )
        offsets: dict[str, float] = {}
        for q, v in (setup_offsets or {}).items():
            ch = CHANNELS.lookup(q)
            if ch not in channels:
                raise ChannelError(
                    q, [f"set-up offset given for channel {ch.number} ({ch.name}), which has no values"]
                )
            offsets[ch.name] = float(v)
        order = np.argsort([ch.number for ch in channels], kind="stable")
        return cls(
            time,
            data[:, order] if data.size else data,
            [channels[i] for i in order],
            setup_offsets=offsets,
            phases=phases,
            vehicle_name=vehicle_name,
            metadata=metadata,
        )

    # ------------------------------------------------------------------ access
    @property
    def time(self) -> np.ndarray:
        """Sample times (s), read-only."""
        return self._time

    @property
    def schedule(self) -> Schedule | None:
        """The schedule the run followed: the one given, else the one recorded in the metadata
        (``schedule_data``, which the rig writes and every result file carries); None for a result
        that has neither (built from channels alone)."""
        if self._schedule is None and isinstance(self.metadata.get("schedule_data"), Mapping):
            self._schedule = Schedule.from_record(self.metadata["schedule_data"])
        return self._schedule

    @property
    def vehicle_data(self) -> Mapping[str, Any] | None:
        """The vehicle data the run used, as the FMU read it (metadata ``vehicle_data``, file units);
        None when the result does not carry it."""
        data = self.metadata.get("vehicle_data")
        return data if isinstance(data, Mapping) else None

    @property
    def data(self) -> np.ndarray:
        """The samples of every channel (rows: samples, columns: :attr:`channels`), read-only."""
        return self._data

    @property
    def channels(self) -> tuple[Channel, ...]:
        """The channels recorded, in number order."""
        return self._channels

    @property
    def phases(self) -> Mapping[str, tuple[float, float]]:
        """Phase name -> (t0, t1) in s, from the schedule."""
        return self._phases

    @property
    def setup_offsets(self) -> Mapping[str, float]:
        """Channel name -> set-up offset in the channel's unit (NaN if the axes were never locked)."""
        return self._setup_offsets

    def __len__(self) -> int:
        return self._time.size

    def __repr__(self) -> str:
        span = f"{self._time[0]:.6g}..{self._time[-1]:.6g} s" if self._time.size else "empty"
        return (
            f"KCResult({self.metadata.get('schedule', '')!r}, vehicle {self.vehicle_name!r}, {span}, "
            f"{len(self._time)} samples, {len(self._channels)} channels)"
        )

    def channel(self, query: int | str | Channel) -> Channel:
        """The :class:`Channel` for a number, name, rig-style name or FMU variable name."""
        try:
            ch = self._table.lookup(query)
        except ChannelError:
            if query in CHANNELS:
                known = CHANNELS.lookup(query)  # type: ignore[arg-type]
                raise ChannelError(
                    query, [f"channel {known.number} ({known.name}) is not recorded in this result"]
                ) from None
            raise ChannelError(
                query, CHANNELS._suggest(str(query)) if isinstance(query, str) else ()
            ) from None
        return ch

    def get_channel(self, query: int | str | Channel) -> np.ndarray:
        """The samples of a channel in its unit (read-only view).

        ``query`` is a channel number (``4``), name (``"FL toe"``), rig-style name
        (``"FrontLHwheeltoeindeg"``) or FMU variable (``"FL.toe"``). Raises ChannelError with
        close matches when unknown.
        """
        return self._data[:, self._column[self.channel(query).number]]

    def setup_offset(self, query: int | str | Channel) -> float | None:
        """The set-up offset of a channel in its unit, None if the channel has none."""
        return self._setup_offsets.get(self.channel(query).name)

    def phase_mask(self, name: str) -> np.ndarray:
        """Boolean mask of the samples in phase ``name`` (t0 <= t <= t1); KeyError if unknown."""
        t0, t1 = self._phases[name]
        tol = 1e-9 * max(1.0, abs(t1))
        return (self._time >= t0 - tol) & (self._time <= t1 + tol)

    def channel_table(self) -> pd.DataFrame:
        """The recorded channels as a DataFrame (number, names, unit, set-up offset, ...)."""
        frame = self._table.to_dataframe()
        frame["setup_offset"] = [self._setup_offsets.get(ch.name, math.nan) for ch in self._channels]
        return frame

    # ------------------------------------------------------------------ files: the operator scripts' calls
    # ``result.save_xml("resultfile.xml")`` as on the physical rig. Each method hands the result to the
    # writer of its format (imported here, when called: the formats take a result and never import this
    # class); kcengine.results.files.save/load are the same by suffix.
    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the result in the format its suffix names (``.xml``, ``.csv``, ``.mat``, ``.mf4``);
        returns the path. Atomic: an interrupted write leaves no partial file."""
        from .files import save

        return save(self, path)

    def save_xml(self, path: str | os.PathLike[str]) -> Path:
        """Write the result as kcrig XML (docs/result-files.md), whatever the suffix; returns the path."""
        from .formats.xml import write_xml

        return write_xml(self, path)

    def save_csv(self, path: str | os.PathLike[str]) -> Path:
        """Write the result as CSV with a names row and a units row, whatever the suffix."""
        from .formats.csv import write_csv

        return write_csv(self, path)

    def save_mat(self, path: str | os.PathLike[str]) -> Path:
        """Write the result as a MATLAB v5 .mat file (one variable per channel, by its rig name)."""
        from .formats.mat import write_mat

        return write_mat(self, path)

    def save_mdf(self, path: str | os.PathLike[str]) -> Path:
        """Write the result as ASAM MDF 4.10 (time as master channel)."""
        from .formats.mdf import write_mdf

        return write_mdf(self, path)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> KCResult:
        """Read a result file of any format kcrig writes (by its suffix)."""
        from .files import load

        return load(path)

    @classmethod
    def read_xml(cls, path: str | os.PathLike[str]) -> KCResult:
        """Read a kcrig XML result file."""
        from .formats.xml import read_xml

        return read_xml(path, cls)

    @classmethod
    def read_csv(cls, path: str | os.PathLike[str]) -> KCResult:
        """Read a kcrig CSV result file."""
        from .formats.csv import read_csv

        return read_csv(path)

    @classmethod
    def read_mat(cls, path: str | os.PathLike[str]) -> KCResult:
        """Read a kcrig .mat result file."""
        from .formats.mat import read_mat

        return read_mat(path, cls)

    @classmethod
    def read_mdf(cls, path: str | os.PathLike[str]) -> KCResult:
        """Read a kcrig MDF4 result file."""
        from .formats.mdf import read_mdf

        return read_mdf(path, cls)

    def to_dataframe(self) -> pd.DataFrame:
        """All channels as a DataFrame: columns ``"<name> [<unit>]"``, index ``time [s]``."""
        import pandas as pd

        frame = pd.DataFrame(self._data, columns=[ch.label for ch in self._channels])
        frame.index = pd.Index(self._time, name="time [s]")
        return frame
