"""Plans of tests: the schedule of a :class:`~kcengine.spec.kctest.KCTest` and of a sequence of tests.

The schedule of a test: the standard set-up (:func:`kcengine.plan.standard.setup_segments`, phase
``setup``) with the test's switches, tyre mode and control matrix in force from the start; then the
phase ``hold`` (``hold_time``) with the test's table, pad, controller and steering modes switched on
and no excitation; then the excitation's cycles in the phase named by the row (``bounce``, ``roll``,
...), 0 -> +A -> -A -> 0 per cycle. The set-up test (excitation ``none``) is the set-up alone, for its
cycle time.

Sampling: at the row's sample rate, or per loop (``samples_per_loop`` N > 0, as on a physical rig
that records 1024 samples a loop): the whole run is then sampled at N / cycle time, so every cycle
has exactly N samples at its phase points; the hold is rounded up to whole samples. The result's
metadata records which (``sampling``, ``samples_per_loop``, ``loop_time``).

A :class:`TestPlan` makes the dependence on the set-up explicit: when a test's amplitude refers to
set-up values (static loads, track, wheelbase), its schedule can only be built from the values a run
of its set-up measured. The plan holds that set-up schedule and builds the whole schedule from the
measured values; the rig (:meth:`kcengine.run.rig.VirtualKCTestRig.run_plan`) runs the one, measures,
and runs the other.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..errors import ScheduleError
from ..spec.kctest import KCTest, SetupValues, _sampling_words, _setup_values
from ..spec.layout import COLUMNS, CORNERS, TestSpecError, _fmt
from ..variables import VariableCatalog
from .schedule import Schedule, Segment, Target
from .standard import setup_segments

__all__ = ["TestPlan", "plan_sequence", "plan_test", "schedule_of", "sequence_schedule", "setup_schedule_of"]


@dataclass(frozen=True)
class TestPlan:
    """What to run for one test or a sequence of tests.

    ``setup``: the set-up alone, to be run first and measured, when the amplitudes refer to set-up
    values (else None); ``build``: the whole schedule from those values (None when not needed);
    ``metadata``: what the result's metadata gains (``test_no``, ``test_name`` or ``sequence``, the
    defaults the workbook's blank cells took).
    """

    __test__ = False  # not a pytest test class

    tests: tuple[KCTest, ...]
    setup: Schedule | None
    build: Callable[[SetupValues | None], Schedule] = field(repr=False)
    metadata: Mapping[str, Any] = field(default_factory=dict)


def _defaults_metadata(tests: Sequence[KCTest]) -> dict[str, Any]:
    used = {t.test_no: t.defaults_used for t in tests if t.defaults_used}
    return {"defaults_used": used} if used else {}


def plan_test(test: KCTest, catalog: VariableCatalog | None = None) -> TestPlan:
    """The plan of one test; ``catalog``: the FMU variables to check it against."""
    test.validate(catalog)
    return TestPlan(
        (test,),
        setup_schedule_of(test) if test.needs_setup_values else None,
        lambda setup: schedule_of(test, setup, catalog),
        {"test_no": test.test_no, "test_name": test.name, "test_spec": test.spec_values(),
         **_defaults_metadata([test])},
    )


def plan_sequence(tests: Sequence[KCTest], catalog: VariableCatalog | None = None) -> TestPlan:
    """The plan of several tests chained in one run (see :func:`sequence_schedule`)."""
    tests = tuple(tests)
    for t in tests:
        t.validate(catalog)
    needs = any(t.needs_setup_values for t in tests)
    return TestPlan(
        tests,
        setup_schedule_of(tests[0]) if needs and tests else None,
        lambda setup: sequence_schedule(tests, setup, catalog),
        {"sequence": [t.test_no for t in tests], **_defaults_metadata(tests)},
    )


def _initial_events(test: KCTest) -> dict[str, Target]:
    """Switches and modes in force from the start (so the set-up is done with them)."""
    out: dict[str, Target] = {
        "tyre_mode": test.tyre_mode,
        "power_assist": test.power_assist,
        "arb_connected_F": test.arb_connected_F,
    }
    for c in ("FL", "FR"):
        out[f"{c}.tie_rod_connected"] = getattr(test, f"tie_rod_connected_{c}")
    for c in CORNERS:
        out[f"{c}.brake_on"] = getattr(test, f"brake_on_{c}")
    return out


def _matrix(test: KCTest) -> dict[str, float]:
    """Nonzero control-matrix entries by FMU input (constant through the run)."""
    out = {}
    for c in CORNERS:
        for dof in ("z", "roll", "pitch"):
            value = float(getattr(test, f"ctrl_{dof}_{c}"))
            if value != 0.0:
                out[f"{c}.ctrl_{dof}"] = value
    return out


def _test_modes(test: KCTest) -> dict[str, Target]:
    """Modes switched on at the start of the hold phase."""
    out: dict[str, Target] = {
        "table_z_mode": test.table_z_mode,
        "table_roll_mode": test.table_roll_mode,
        "table_pitch_mode": test.table_pitch_mode,
        "ctrl_kind": test.ctrl_kind,
        "steering_mode": test.steering_mode,
    }
    for c in CORNERS:
        out[f"{c}.ctrl_quantity"] = getattr(test, f"ctrl_quantity_{c}")
        for axis in ("x", "y", "yaw"):
            out[f"{c}.pad_{axis}_mode"] = getattr(test, f"pad_{axis}_mode_{c}")
    return out


def _setup_part(test: KCTest) -> tuple[list[Segment], dict[str, float]]:
    rate = test.rate
    duration = test.cycle_time if test.excitation == "none" else None
    segments = setup_segments(rate, duration)
    matrix = _matrix(test)
    first = segments[0]
    segments[0] = Segment(
        first.name, first.duration, {**_initial_events(test), **matrix, **first.targets}
    )
    return segments, matrix


def _label(test: KCTest) -> str:
    return f"{test.test_no} {test.name}"


def setup_schedule_of(test: KCTest) -> Schedule:
    """The test's set-up alone (the same first samples as :func:`schedule_of`), to measure the
    set-up values relative amplitudes refer to."""
    segments, matrix = _setup_part(test)
    return Schedule.segments(
        segments,
        test.rate,
        initial=matrix,
        name=f"{_label(test)} (set-up)",
        samples_per_loop=test.samples_per_loop,
    )


def schedule_of(
    test: KCTest,
    setup: SetupValues | Mapping[str, float] | None = None,
    catalog: VariableCatalog | None = None,
) -> Schedule:
    """The test as a :class:`Schedule`: set-up, hold, then the excitation's cycles (see the module).

    ``setup``: the :class:`SetupValues` of a set-up run (or just the static loads by corner, N),
    needed when the amplitude code refers to set-up values. ``catalog``: the FMU variables to
    check the resolved amplitudes against. Raises :class:`TestSpecError`.
    """
    test.validate(catalog)
    values = _setup_values(setup)
    amps = test.amplitudes(values)
    if test.code.reference:
        ref = test.code.reference

        def detail(name: str) -> str:
            if ref == "static_load":
                c = name.split(".")[0]
                return f" (x {c} weight {_fmt(test.weight(c))} x static load {_fmt(values.fz[c])} N)"
            return f" ({ref.replace('_', ' ')} at set-up)"

        errors = test.range_errors(amps, catalog, detail)
        if errors:
            raise errors[0]
    segments, matrix = _setup_part(test)
    modes = _test_modes(test)
    if test.excitation != "none":
        sweep = _sweep_segments(test.phase, amps, test.cycle_time, test.cycles, test.waveform)
        if test.hold_duration > 0:
            segments.append(Segment("hold", test.hold_duration, modes))
        else:
            sweep[0] = Segment(sweep[0].name, sweep[0].duration, {**modes, **sweep[0].targets})
        segments += sweep
    try:
        return Schedule.segments(
            segments,
            test.rate,
            initial=matrix,
            name=_label(test),
            variables=catalog,
            samples_per_loop=test.samples_per_loop,
        )
    except ScheduleError as exc:
        raise TestSpecError(
            None, None, None, "a test that makes a valid schedule", str(exc), test_no=test.test_no
        ) from exc


def _sweep_segments(
    phase: str, amplitudes: Mapping[str, float], period_s: float, cycles: int, waveform: str
) -> list[Segment]:
    """Every input 0 -> +A -> -A -> 0 together, ``cycles`` times (triangle ramps or a sine), in ``phase``."""
    if waveform == "triangle":
        up = dict(amplitudes)
        down = {k: -a for k, a in amplitudes.items()}
        zero = {k: 0.0 for k in amplitudes}
        cycle = [
            Segment(phase, period_s / 4, up),
            Segment(phase, period_s / 2, down),
            Segment(phase, period_s / 4, zero),
        ]
        return cycle * cycles
    omega = 2.0 * math.pi / period_s

    def wave(a: float) -> Callable[[float], float]:
        return lambda tau: a * math.sin(omega * tau)

    return [Segment(phase, period_s * cycles, {k: wave(a) for k, a in amplitudes.items()})]


def sequence_schedule(
    tests: Sequence[KCTest],
    setup: SetupValues | Mapping[str, float] | None = None,
    catalog: VariableCatalog | None = None,
) -> Schedule:
    """Several tests chained in one run, state kept: the first test's set-up, then for each test a
    hold (a sample for its switches and control matrix, one for its modes, then its hold time) and
    its excitation. Phases are named ``"<test no> <phase>"``. All tests need the same sample rate
    (per loop: the same samples per loop and cycle time, or a per-loop rate equal to the others' rate).
    """
    if not tests:
        raise TestSpecError(None, None, None, "at least one test", "none")
    first = tests[0]
    values = _setup_values(setup)
    rate = first.rate
    segments, matrix = _setup_part(first)
    for t in tests:
        t.validate(catalog)
        if not math.isclose(t.rate, rate, rel_tol=1e-12):
            column = COLUMNS["samples_per_loop" if t.per_loop else "sample_rate"].heading
            raise TestSpecError(None, None, column, f"a sample rate of {rate:.6g} Hz, as test {first.test_no}",
                                f"{t.rate:.6g} Hz{_sampling_words(t)}", test_no=t.test_no)
        if t.excitation == "none":
            continue
        amps = t.amplitudes(values)
        entries = {f"{c}.ctrl_{d}": float(getattr(t, f"ctrl_{d}_{c}")) for c in CORNERS for d in ("z", "roll", "pitch")}
        dt = 1.0 / rate
        # Switches and the control matrix first, then the modes: a controlled DOF must never see a
        # matrix column that is still zero (its control equation would be empty).
        segments.append(Segment(f"{t.test_no} hold", dt, {**_initial_events(t), **entries}))
        segments.append(Segment(f"{t.test_no} hold", dt, _test_modes(t)))
        if t.hold_duration > 2 * dt:
            segments.append(Segment(f"{t.test_no} hold", t.hold_duration - 2 * dt, {}))
        for seg in _sweep_segments(t.phase, amps, t.cycle_time, t.cycles, t.waveform):
            segments.append(Segment(f"{t.test_no} {seg.name}", seg.duration, seg.targets))
    name = "sequence " + " ".join(t.test_no for t in tests)
    loops = {(t.samples_per_loop, t.cycle_time) for t in tests if t.excitation != "none"}
    per_loop = next(iter(loops))[0] if len(loops) == 1 else 0  # one loop length for all, or none
    try:
        return Schedule.segments(
            segments, rate, initial=matrix, name=name, variables=catalog, samples_per_loop=per_loop
        )
    except ScheduleError as exc:
        raise TestSpecError(None, None, None, "tests that chain into a valid schedule", str(exc)) from exc

