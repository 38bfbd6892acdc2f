"""Results of a rig run: channels by number or name, in engineering units, with set-up offsets.

CSV format written by :meth:`KCResult.to_csv` (and read back by :meth:`KCResult.read_csv`)::

    #kcrig result,1                 <- format marker and version
    #vehicle,kcrig example compact car
    #...,...                        <- further metadata (key, value; values may be JSON)
    #phase,bounce,0.1,45.1          <- one line per phase: name, t0, t1 (s)
    #channel,1,2,...                <- channel numbers, one per column after time
    #setup_offset,,12.5,...         <- set-up offsets in the channel unit ('' = none)
    time,FL wheel centre x,...      <- names row
    s,mm,...                        <- units row
    0,0.0,...                       <- data, one row per sample

Lines starting with '#' are comments to most CSV readers, so ``pandas.read_csv(path,
comment='#', header=[0, 1])`` reads the names and units rows and the data; the ``#channel`` and
``#setup_offset`` lines keep their values in the column of the channel they belong to.
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from ..channels import CHANNELS, Channel, ChannelTable
from ..errors import ChannelError

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["KCResult"]

CSV_FORMAT = "1"


def _readonly(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


class KCResult:
    """The channels recorded in one run, sampled at ``time``.

    Build one with :meth:`VirtualKCTestRig.run`, :meth:`from_channels` (synthetic data, for
    metrics and tests) or :meth:`read_csv`.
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
        self._table = ChannelTable(channels, source="result")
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

    def to_dataframe(self) -> pd.DataFrame:
        """All channels as a DataFrame: columns ``"<name> [<unit>]"``, index ``time [s]``."""
        import pandas as pd

        frame = pd.DataFrame(self._data, columns=[ch.label for ch in self._channels])
        frame.index = pd.Index(self._time, name="time [s]")
        return frame

    # ------------------------------------------------------------------ files
    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """Write the result as CSV (format in the module docstring); returns the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("w", newline="", encoding="utf-8") as f:
            writer = csv.writer(f, lineterminator="\n")
            writer.writerow(["#kcrig result", CSV_FORMAT])
            writer.writerow(["#vehicle", self.vehicle_name])
            for key, value in self.metadata.items():
                if key == "vehicle":
                    continue
                writer.writerow([f"#{key}", json.dumps(value, default=str)])  # strings too: "4.1" stays text
            for name, (t0, t1) in self._phases.items():
                writer.writerow(["#phase", name, repr(t0), repr(t1)])
            writer.writerow(["#channel", *(ch.number for ch in self._channels)])
            writer.writerow(
                ["#setup_offset", *(_fmt_num(self._setup_offsets.get(ch.name)) for ch in self._channels)]
            )
            writer.writerow(["time", *(ch.name for ch in self._channels)])
            writer.writerow(["s", *(ch.unit for ch in self._channels)])
            table = np.column_stack([self._time, self._data]) if self._data.size else self._time[:, None]
            np.savetxt(f, table, delimiter=",", fmt="%.17g")  # 17 digits: every double reads back exactly
        return path

    @classmethod
    def read_csv(cls, path: str | os.PathLike[str]) -> KCResult:
        """Read a file written by :meth:`to_csv`."""
        path = Path(path)
        metadata: dict[str, Any] = {}
        phases: dict[str, tuple[float, float]] = {}
        numbers: list[int] = []
        offsets_text: list[str] = []
        vehicle = ""
        header: list[list[str]] = []
        with path.open(newline="", encoding="utf-8") as f:
            reader = csv.reader(f)
            for row in reader:
                if not row:
                    continue
                tag = row[0]
                if tag.startswith("#"):
                    key = tag[1:]
                    if key == "kcrig result":
                        continue
                    if key == "vehicle":
                        vehicle = row[1] if len(row) > 1 else ""
                    elif key == "phase":
                        phases[row[1]] = (float(row[2]), float(row[3]))
                    elif key == "channel":
                        numbers = [int(v) for v in row[1:]]
                    elif key == "setup_offset":
                        offsets_text = row[1:]
                    else:
                        metadata[key] = _maybe_json(row[1] if len(row) > 1 else "")
                    continue
                header.append(row)
                if len(header) == 2:
                    break
            table = np.loadtxt(f, delimiter=",", ndmin=2)
        if len(header) < 2 or header[0][0] != "time":
            raise ValueError(f"{path}: not a kcrig result file (no names and units rows)")
        names = header[0][1:]
        if not numbers:
            numbers = [CHANNELS.lookup(n).number for n in names]
        channels = []
        for number, name in zip(numbers, names):
            ch = CHANNELS.lookup(number)
            if ch.name != name:
                raise ValueError(
                    f"{path}: channel {number} is named {name!r} in the file, {ch.name!r} in the table"
                )
            channels.append(ch)
        offsets = {
            ch.name: float(text)
            for ch, text in zip(channels, offsets_text + [""] * len(channels))
            if text != ""
        }
        if table.size == 0:
            table = np.empty((0, len(channels) + 1))
        metadata["vehicle"] = vehicle
        return cls(
            table[:, 0],
            table[:, 1:],
            channels,
            setup_offsets=offsets,
            phases=phases,
            vehicle_name=vehicle,
            metadata=metadata,
        )

    # ------------------------------------------------------------------ XML, MATLAB and MDF4 files
    def save_xml(self, path: str | os.PathLike[str]) -> Path:
        """Write the result as kcrig XML (docs/result-files.md), atomically; returns the path."""
        from .formats.xml import write_xml

        return write_xml(self, path)

    @classmethod
    def load_xml(cls, path: str | os.PathLike[str]) -> KCResult:
        """Read a file written by :meth:`save_xml` (bit-exact)."""
        from .formats.xml import read_xml

        return read_xml(path, cls)

    def save_mat(self, path: str | os.PathLike[str]) -> Path:
        """Write the result as MATLAB .mat, one variable per channel by rig name; returns the path."""
        from .formats.mat import write_mat

        return write_mat(self, path)

    @classmethod
    def load_mat(cls, path: str | os.PathLike[str]) -> KCResult:
        """Read a file written by :meth:`save_mat` (bit-exact)."""
        from .formats.mat import read_mat

        return read_mat(path, cls)

    def save_mdf(self, path: str | os.PathLike[str]) -> Path:
        """Write the result as ASAM MDF4 (.mf4), time as master, atomically; returns the path."""
        from .formats.mdf import write_mdf

        return write_mdf(self, path)

    @classmethod
    def load_mdf(cls, path: str | os.PathLike[str]) -> KCResult:
        """Read a file written by :meth:`save_mdf` (bit-exact)."""
        from .formats.mdf import read_mdf

        return read_mdf(path, cls)

    # ------------------------------------------------------------------ metrics
    def metrics(self) -> pd.DataFrame:
        """The K&C metrics of the standard test this result is of (:func:`kcengine.analysis.metrics.standard_metrics`):
        chosen by the metadata ``test_no``, else by the phases; columns metric, location, value, unit,
        description (NaN where the test that yields a metric was not run)."""
        from ..analysis.metrics import standard_metrics

        return standard_metrics(self)


def _fmt_num(value: float | None) -> str:
    return "" if value is None else repr(float(value))


def _maybe_json(text: str) -> Any:
    try:
        return json.loads(text)
    except (ValueError, TypeError):
        return text
