"""A K&C test as a time table for the FMU's inputs.

A :class:`Schedule` holds piecewise-linear time tables for Real inputs (SI units, FMU variable
names), switch events for Integer/Boolean inputs, named phase windows for metrics, the stop time
and the sample rate (the communication and output rate). :meth:`Schedule.segments` builds one from
named segments, as Simscape's ``sm_car_maneuverdata_knc`` does: the timeline is the cumulative sum
of the durations and each segment ramps its inputs linearly to its targets.

Sampling is at a rate, or per loop as on a physical rig: ``samples_per_loop = N`` records that the
rate was chosen as N / (the excitation's cycle time), so that each cycle has exactly N samples at
its phase points ``t0 + k T / N``. The grid is the same uniform one either way; ``samples_per_loop``
says how it was chosen (:attr:`Schedule.sampling`, copied into the result's metadata).

Timing rules (the runner relies on them):

- sample times are ``t_k = start_time + k * dt`` with ``dt = 1 / sample_rate`` computed from the
  index ``k``, never accumulated; ``stop_time`` must be a whole number of samples after the start;
- a Real input at ``t_k`` is its table interpolated linearly at ``t_k`` (held constant before the
  first and after the last point); Real inputs without a table stay at their start value;
- an event takes effect at the first sample time ``>= `` its time; of events at the same time the
  one listed last wins.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, NamedTuple

import numpy as np

from ..errors import ScheduleError
from ..variables import VariableCatalog, default_catalog

__all__ = ["Schedule", "Segment", "Target"]

Target = float | int | bool | Callable[[float], float]
"""A segment target: the value at the end of the segment (Real: ramp to it; Integer/Boolean: switch to it
at the start), or for a Real input a function of the time since the segment start (s) sampled at the
sample times."""

_TIME_EPS = 1e-9  # fraction of a sample treated as "at" the sample time


class Segment(NamedTuple):
    """One named segment of a schedule: its duration (s) and the inputs' targets."""

    name: str
    duration: float
    targets: Mapping[str, Target] = MappingProxyType({})


def _fmt(value: float) -> str:
    return f"{value:.6g}"


def _readonly(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class Schedule:
    """A test as a time table for the FMU's inputs (validated on construction).

    Attributes:
        stop_time: end time of the run (s), a whole number of samples after ``start_time``.
        sample_rate: communication and output rate (Hz).
        inputs: Real input name -> (times in s, values in SI), piecewise linear; times strictly increasing.
        events: (time in s, input name, value) for Integer/Boolean inputs.
        phases: phase name -> (t0, t1) in s, for metrics (e.g. ``"bounce"``).
        start_time: start of the run (s).
        name: a label for results and files.
        variables: the FMU variables to check names and ranges against; None uses
            :func:`kcengine.variables.default_catalog` (the runner checks again against its FMU).
        samples_per_loop: 0 for sampling at ``sample_rate``; N > 0 when the rate is N samples per
            excitation cycle (loop), i.e. the loop lasts N / ``sample_rate`` s.
    """

    stop_time: float
    sample_rate: float
    inputs: Mapping[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    events: Sequence[tuple[float, str, int | bool]] = ()
    phases: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    start_time: float = 0.0
    name: str = ""
    variables: VariableCatalog | None = field(default=None, repr=False)
    samples_per_loop: int = 0

    # ------------------------------------------------------------------ construction and checks
    def __post_init__(self) -> None:
        spl = self.samples_per_loop
        if isinstance(spl, np.integer):
            spl = int(spl)
        if isinstance(spl, bool) or not isinstance(spl, int) or spl < 0:
            raise ScheduleError("samples_per_loop", "an integer >= 0 (0: sampling at the sample rate)", repr(spl))
        object.__setattr__(self, "samples_per_loop", spl)
        for attr in ("stop_time", "sample_rate", "start_time"):
            value = getattr(self, attr)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
                raise ScheduleError(attr, "a number", repr(value))
            if not math.isfinite(float(value)):
                raise ScheduleError(attr, "a finite number", repr(value))
            object.__setattr__(self, attr, float(value))
        if self.sample_rate <= 0.0:
            raise ScheduleError("sample_rate", "a rate > 0 Hz", f"{_fmt(self.sample_rate)} Hz")
        if self.stop_time <= self.start_time:
            raise ScheduleError(
                "stop_time",
                f"a time after start_time = {_fmt(self.start_time)} s",
                f"{_fmt(self.stop_time)} s",
            )
        steps = (self.stop_time - self.start_time) * self.sample_rate
        if abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
            raise ScheduleError(
                "stop_time",
                f"a whole number of samples after start_time (a multiple of 1/sample_rate = "
                f"{_fmt(1.0 / self.sample_rate)} s)",
                f"{_fmt(self.stop_time)} s ({steps:.6g} samples)",
            )

        tables: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        for name, table in dict(self.inputs).items():
            tables[str(name)] = self._check_table(name, table)
        object.__setattr__(self, "inputs", MappingProxyType(tables))

        events: list[tuple[float, str, int | bool]] = []
        for index, event in enumerate(self.events):
            events.append(self._check_event(index, event))
        events.sort(key=lambda e: e[0])  # stable: same-time events keep their order
        object.__setattr__(self, "events", tuple(events))

        phases: dict[str, tuple[float, float]] = {}
        for pname, window in dict(self.phases).items():
            try:
                t0, t1 = (float(v) for v in window)
            except (TypeError, ValueError):
                raise ScheduleError(f"phases[{pname!r}]", "a (t0, t1) pair of times", repr(window)) from None
            if not (math.isfinite(t0) and math.isfinite(t1)) or t1 < t0:
                raise ScheduleError(f"phases[{pname!r}]", "finite times with t0 <= t1", f"({t0}, {t1})")
            phases[str(pname)] = (t0, t1)
        object.__setattr__(self, "phases", MappingProxyType(phases))

        catalog = self.variables if self.variables is not None else default_catalog()
        if catalog is not None:
            self.validate(catalog)

    def _check_table(self, name: str, table: Any) -> tuple[np.ndarray, np.ndarray]:
        try:
            times, values = table
            t = np.array(times, dtype=float, ndmin=1)
            v = np.array(values, dtype=float, ndmin=1)
        except (TypeError, ValueError):
            raise ScheduleError(
                name, "a (times, values) pair of number sequences", repr(table)[:80]
            ) from None
        if t.ndim != 1 or v.ndim != 1 or t.size != v.size or t.size == 0:
            raise ScheduleError(
                name, "times and values of the same length >= 1", f"{t.size} times and {v.size} values"
            )
        for label, arr in (("times", t), ("values", v)):
            bad = np.flatnonzero(~np.isfinite(arr))
            if bad.size:
                raise ScheduleError(name, f"finite {label}", f"{arr[bad[0]]} at index {bad[0]}")
        steps = np.diff(t)
        bad = np.flatnonzero(steps <= 0.0)
        if bad.size:
            i = int(bad[0]) + 1
            raise ScheduleError(
                name,
                "strictly increasing times",
                f"t[{i}] = {_fmt(t[i])} s after t[{i - 1}] = {_fmt(t[i - 1])} s",
            )
        return _readonly(t), _readonly(v)

    def _check_event(self, index: int, event: Any) -> tuple[float, str, int | bool]:
        label = f"events[{index}]"
        try:
            time, name, value = event
        except (TypeError, ValueError):
            raise ScheduleError(label, "a (time, input name, value) triple", repr(event)) from None
        if isinstance(time, bool) or not isinstance(time, (int, float, np.floating, np.integer)):
            raise ScheduleError(label, "a time in s", repr(time))
        time = float(time)
        if not math.isfinite(time) or not (self.start_time - _TIME_EPS <= time <= self.stop_time + _TIME_EPS):
            raise ScheduleError(
                f"{label} ({name})",
                f"a time within [{_fmt(self.start_time)}, {_fmt(self.stop_time)}] s",
                f"{_fmt(time)} s",
            )
        if isinstance(value, (np.bool_, np.integer)):
            value = value.item()
        if not isinstance(value, (bool, int)):
            raise ScheduleError(str(name), "an integer or boolean event value", repr(value))
        return time, str(name), value

    def validate(self, catalog: VariableCatalog) -> None:
        """Check input names, types and ranges against the FMU's variables; raise :class:`ScheduleError`."""
        for name, (_, values) in self.inputs.items():
            var = _input_variable(catalog, name, ("Real",))
            lo = var.min if var.min is not None else -math.inf
            hi = var.max if var.max is not None else math.inf
            bad = np.flatnonzero((values < lo) | (values > hi))
            if bad.size:
                i = int(bad[0])
                t = self.inputs[name][0][i]
                raise ScheduleError(
                    name,
                    f"values within [{_fmt(lo)}, {_fmt(hi)}] {var.unit}".rstrip(),
                    f"{_fmt(values[i])} {var.unit} at t = {_fmt(t)} s".replace("  ", " "),
                )
        for time, name, value in self.events:
            var = _input_variable(catalog, name, ("Integer", "Boolean"))
            if var.type == "Boolean":
                if value not in (0, 1):
                    raise ScheduleError(
                        name, "a boolean (True/False or 0/1)", f"{value!r} at t = {_fmt(time)} s"
                    )
            else:
                if isinstance(value, bool):
                    raise ScheduleError(name, "an integer", f"{value!r} at t = {_fmt(time)} s")
                lo = var.min if var.min is not None else -math.inf
                hi = var.max if var.max is not None else math.inf
                if not lo <= value <= hi:
                    raise ScheduleError(
                        name, f"an integer within [{_fmt(lo)}, {_fmt(hi)}]", f"{value} at t = {_fmt(time)} s"
                    )

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        """Pickle by the constructor arguments (the mappings are read-only views)."""
        return (
            Schedule,
            (
                self.stop_time,
                self.sample_rate,
                {k: (np.array(t), np.array(v)) for k, (t, v) in self.inputs.items()},
                list(self.events),
                dict(self.phases),
                self.start_time,
                self.name,
                self.variables,
                self.samples_per_loop,
            ),
        )

    def to_record(self) -> dict[str, Any]:
        """The schedule as plain JSON-able data (floats exact through JSON), for result files;
        :meth:`from_record` rebuilds it. The catalog is not part of it."""
        return {
            "name": self.name,
            "start_time": self.start_time,
            "stop_time": self.stop_time,
            "sample_rate": self.sample_rate,
            "samples_per_loop": self.samples_per_loop,
            "inputs": {k: [[float(x) for x in t], [float(x) for x in v]] for k, (t, v) in self.inputs.items()},
            "events": [[float(t), name, value if isinstance(value, bool) else int(value)] for t, name, value in self.events],
            "phases": {k: [t0, t1] for k, (t0, t1) in self.phases.items()},
        }

    @classmethod
    def from_record(cls, record: Mapping[str, Any], variables: VariableCatalog | None = None) -> Schedule:
        """The schedule of :meth:`to_record`; raises :class:`ScheduleError` when it is not one."""
        try:
            return cls(
                stop_time=record["stop_time"],
                sample_rate=record["sample_rate"],
                inputs={k: (np.asarray(t, dtype=float), np.asarray(v, dtype=float))
                        for k, (t, v) in record["inputs"].items()},
                events=[(t, name, value) for t, name, value in record["events"]],
                phases={k: (t0, t1) for k, (t0, t1) in record["phases"].items()},
                start_time=record["start_time"],
                name=record["name"],
                variables=variables,
                samples_per_loop=record["samples_per_loop"],
            )
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise ScheduleError("schedule record", "the record of Schedule.to_record", repr(exc)) from None

    # ------------------------------------------------------------------ the time grid
    @property
    def loop_time(self) -> float | None:
        """Length of one loop (s) for per-loop sampling, None for sampling at a rate."""
        return self.samples_per_loop / self.sample_rate if self.samples_per_loop else None

    @property
    def sampling(self) -> dict[str, Any]:
        """How the samples were chosen, for result metadata: ``mode`` ("rate" or "per loop"),
        ``sample_rate`` (Hz), ``samples_per_loop`` and ``loop_time`` (s; None at a rate)."""
        return {
            "mode": "per loop" if self.samples_per_loop else "rate",
            "sample_rate": self.sample_rate,
            "samples_per_loop": self.samples_per_loop or None,
            "loop_time": self.loop_time,
        }

    @property
    def n_steps(self) -> int:
        """Number of communication steps (samples - 1)."""
        return round((self.stop_time - self.start_time) * self.sample_rate)

    @property
    def n_samples(self) -> int:
        """Number of output samples, including the one at ``start_time``."""
        return self.n_steps + 1

    @property
    def step_size(self) -> float:
        """Communication step (s)."""
        return 1.0 / self.sample_rate

    @property
    def times(self) -> np.ndarray:
        """Sample times ``t_k = start_time + k * dt`` (from the index, never accumulated)."""
        return self.start_time + np.arange(self.n_samples) * self.step_size

    def sample_index(self, time: float) -> int:
        """Index of the first sample at or after ``time`` (clipped to the run)."""
        k = math.ceil((time - self.start_time) * self.sample_rate - _TIME_EPS)
        return min(max(k, 0), self.n_steps)

    def real_values(self, names: Sequence[str], defaults: Sequence[float]) -> np.ndarray:
        """Real inputs at every sample: array (n_samples, len(names)); unscheduled inputs get ``defaults``."""
        times = self.times
        out = np.empty((times.size, len(names)), dtype=np.float64)
        out[:] = np.asarray(defaults, dtype=np.float64)  # row by row, not a strided column per input
        for j, name in enumerate(names):
            table = self.inputs.get(name)
            if table is not None:
                out[:, j] = np.interp(times, table[0], table[1])
        return out

    def discrete_values(self, names: Sequence[str], defaults: Sequence[int]) -> np.ndarray:
        """Integer/Boolean inputs at every sample as int32: array (n_samples, len(names))."""
        out = np.empty((self.n_samples, len(names)), dtype=np.int32)
        out[:] = np.asarray(defaults, dtype=np.int32) if len(names) else 0
        column = {name: j for j, name in enumerate(names)}
        for time, name, value in self.events:
            j = column.get(name)
            if j is not None:
                out[self.sample_index(time) :, j] = int(value)
        return out

    def phase_indices(self, name: str) -> slice:
        """Samples of the phase ``name`` (t0 <= t_k <= t1) as a slice; KeyError if unknown."""
        t0, t1 = self.phases[name]
        k0 = self.sample_index(t0)
        k1 = math.floor((t1 - self.start_time) * self.sample_rate + _TIME_EPS)
        return slice(k0, min(k1, self.n_steps) + 1)

    def __repr__(self) -> str:
        inputs = ", ".join(self.inputs) or "none"
        return (
            f"Schedule({self.name!r}, {_fmt(self.start_time)}..{_fmt(self.stop_time)} s at "
            f"{_fmt(self.sample_rate)} Hz"
            + (f" ({self.samples_per_loop} per {_fmt(self.loop_time or 0.0)} s loop)" if self.samples_per_loop else "")
            + f", inputs: {inputs}, {len(self.events)} events, "
            f"phases: {', '.join(self.phases) or 'none'})"
        )

    # ------------------------------------------------------------------ segments
    @classmethod
    def segments(
        cls,
        segments: Iterable[Segment | tuple[str, float, Mapping[str, Target]]],
        sample_rate: float,
        *,
        initial: Mapping[str, float] | None = None,
        events: Sequence[tuple[float, str, int | bool]] = (),
        start_time: float = 0.0,
        name: str = "",
        variables: VariableCatalog | None = None,
        samples_per_loop: int = 0,
    ) -> Schedule:
        """Build a schedule from named segments (name, duration in s, targets).

        The timeline is the cumulative sum of the durations. In each segment every Real input named
        in its targets ramps linearly from its value at the segment start to the target at the
        segment end (or follows a function of the time since the segment start, sampled at the
        sample times); Real inputs not named hold their value. Integer/Boolean targets switch at the
        segment start (an event). Which inputs are Real is taken from ``variables`` (or the default
        catalog); without any catalog, bool and int targets are events and float targets ramps.
        Each segment name becomes a phase; a name used more than once gets the span from the start
        of its first segment to the end of its last. ``initial`` overrides the start values of Real
        inputs (otherwise the FMU's start values, or 0). ``samples_per_loop``: see :class:`Schedule`.
        """
        catalog = variables if variables is not None else default_catalog()
        segs = [s if isinstance(s, Segment) else Segment(*s) for s in segments]
        if not segs:
            raise ScheduleError("segments", "at least one segment", "none")
        if (
            isinstance(sample_rate, bool)
            or not isinstance(sample_rate, (int, float))
            or not math.isfinite(sample_rate)
            or sample_rate <= 0
        ):
            raise ScheduleError("sample_rate", "a finite rate > 0 Hz", repr(sample_rate))
        dt = 1.0 / float(sample_rate)

        def is_real(input_name: str, value: Target) -> bool:
            if catalog is not None and input_name in catalog:
                return catalog[input_name].type == "Real"
            return callable(value) or not isinstance(value, (bool, int, np.bool_, np.integer))

        edges = [float(start_time)]
        for seg in segs:
            if not isinstance(seg.duration, (int, float)) or isinstance(seg.duration, bool):
                raise ScheduleError(f"segment {seg.name!r}", "a duration in s", repr(seg.duration))
            if not math.isfinite(seg.duration) or seg.duration <= 0:
                raise ScheduleError(f"segment {seg.name!r}", "a duration > 0 s", f"{seg.duration!r}")
            edges.append(edges[-1] + float(seg.duration))
        stop = edges[-1]
        n = (stop - start_time) / dt
        if abs(n - round(n)) <= 1e-6 * max(1.0, n):
            stop = start_time + round(n) * dt  # remove round-off of the cumulative sum

        real_names: list[str] = []
        for seg in segs:
            for input_name, value in seg.targets.items():
                if is_real(input_name, value) and input_name not in real_names:
                    real_names.append(input_name)

        def start_value(input_name: str) -> float:
            if initial is not None and input_name in initial:
                return float(initial[input_name])
            if catalog is not None and input_name in catalog and catalog[input_name].start is not None:
                return float(catalog[input_name].start)  # type: ignore[arg-type]
            return 0.0

        knots: dict[str, tuple[list[float], list[float]]] = {
            n_: ([float(start_time)], [start_value(n_)]) for n_ in real_names
        }
        all_events: list[tuple[float, str, int | bool]] = []
        phases: dict[str, tuple[float, float]] = {}
        for i, seg in enumerate(segs):
            t0, t1 = edges[i], (edges[i + 1] if i + 1 < len(segs) else stop)
            first = phases.get(seg.name)
            phases[seg.name] = (first[0] if first else t0, t1)
            for input_name, value in seg.targets.items():
                if input_name in knots:
                    continue
                if isinstance(value, (np.bool_, np.integer)):
                    value = value.item()
                if not isinstance(value, (bool, int)):
                    raise ScheduleError(
                        input_name, "an integer or boolean target (a discrete input)", repr(value)
                    )
                all_events.append((t0, input_name, value))
            for input_name, (ts, vs) in knots.items():
                target = seg.targets.get(input_name)
                if target is None:
                    ts.append(t1)
                    vs.append(vs[-1])
                elif callable(target):
                    k0 = math.floor((t0 - start_time) / dt + _TIME_EPS) + 1
                    k1 = math.ceil((t1 - start_time) / dt - _TIME_EPS)
                    for k in range(k0, k1):
                        tk = start_time + k * dt
                        ts.append(tk)
                        vs.append(float(target(tk - t0)))
                    ts.append(t1)
                    vs.append(float(target(t1 - t0)))
                else:
                    if isinstance(target, bool) or not isinstance(
                        target, (int, float, np.floating, np.integer)
                    ):
                        raise ScheduleError(input_name, "a number or a function of time", repr(target))
                    ts.append(t1)
                    vs.append(float(target))
        all_events.extend(events)
        return cls(
            stop_time=stop,
            sample_rate=sample_rate,
            inputs={k: (np.array(v[0]), np.array(v[1])) for k, v in knots.items()},
            events=all_events,
            phases=phases,
            start_time=start_time,
            name=name,
            variables=variables,
            samples_per_loop=samples_per_loop,
        )


def _input_variable(catalog: VariableCatalog, name: str, types: tuple[str, ...]):
    kinds = " or ".join(types)
    var = catalog.get(name)
    if var is None or var.causality != "input":
        candidates = [v.name for v in catalog.inputs if v.type in types]
        near = difflib.get_close_matches(name, candidates, n=3, cutoff=0.5)
        hint = f"; did you mean {', '.join(repr(c) for c in near)}?" if near else ""
        what = "unknown name" if var is None else f"a variable with causality {var.causality}"
        raise ScheduleError(
            name, f"an {kinds} input of the FMU (one of: {', '.join(candidates)})", what + hint
        )
    if var.type not in types:
        raise ScheduleError(
            name,
            f"an {kinds} input ({'use events for Integer/Boolean inputs' if 'Real' in types else 'use inputs'})",
            f"a {var.type} input",
        )
    return var
