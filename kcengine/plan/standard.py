"""Standard K&C schedules, each starting with the set-up phase.

Every run starts from a reset FMU, so every standard schedule begins with the same set-up
(:func:`setup_segments`): the table is released (all table modes 0) and the vehicle settles under
gravity; at the second sample ``coord_system_set`` goes true (axes locked, references stored); from
the third sample on the table modes are 1 (position) with the table at its stored reference pose,
so the body stays where it settled. The test segments follow.

Amplitudes are in SI (m, rad); phase names are the keys of ``Schedule.phases`` used by
:mod:`kcengine.analysis.metrics` (``"setup"``, ``"bounce"``, ``"roll"``, ``"steering"``).
"""

from __future__ import annotations

import math

from ..errors import ScheduleError
from .schedule import Schedule, Segment, Target

__all__ = [
    "TABLE_MODES",
    "bounce_schedule",
    "roll_schedule",
    "setup_schedule",
    "setup_segments",
    "steering_schedule",
    "sweep_segments",
]

TABLE_MODES = ("table_z_mode", "table_roll_mode", "table_pitch_mode")
"""The table DOF mode inputs (0 released, 1 position)."""

DEFAULT_SAMPLE_RATE = 100.0
DEFAULT_SETUP_S = 0.1  # or 3 samples, whichever is longer
DEFAULT_PERIOD_S = 45.0


def setup_segments(
    sample_rate: float = DEFAULT_SAMPLE_RATE, duration_s: float | None = None
) -> list[Segment]:
    """The set-up phase as segments (all named ``"setup"``), at least three samples long.

    Sample 0: table released (modes 0), ``coord_system_set`` false. Sample 1: ``coord_system_set``
    true. Sample 2 on: table modes 1 (position), holding the settled pose. ``duration_s`` None
    gives 0.1 s or 3 samples, whichever is longer.
    """
    if (
        isinstance(sample_rate, bool)
        or not isinstance(sample_rate, (int, float))
        or not 0 < sample_rate < math.inf
    ):
        raise ScheduleError("sample_rate", "a finite rate > 0 Hz", repr(sample_rate))
    dt = 1.0 / sample_rate
    if duration_s is None:
        duration_s = max(3, math.ceil(DEFAULT_SETUP_S * sample_rate - 1e-9)) * dt
    n = round(duration_s * sample_rate)
    if n < 3 or abs(n - duration_s * sample_rate) > 1e-6 * max(1.0, n):
        raise ScheduleError(
            "setup duration_s",
            f"a whole number >= 3 of samples at {sample_rate:g} Hz (>= {3 * dt:g} s)",
            f"{duration_s:g} s",
        )
    released: dict[str, Target] = {mode: 0 for mode in TABLE_MODES}
    released["coord_system_set"] = False
    held: dict[str, Target] = {mode: 1 for mode in TABLE_MODES}
    return [
        Segment("setup", dt, released),
        Segment("setup", dt, {"coord_system_set": True}),
        Segment("setup", (n - 2) * dt, held),
    ]


def setup_schedule(sample_rate: float = DEFAULT_SAMPLE_RATE, duration_s: float | None = None) -> Schedule:
    """Set-up only: settle, lock the axes, hold the table in position (see :func:`setup_segments`)."""
    return Schedule.segments(setup_segments(sample_rate, duration_s), sample_rate, name="setup")


def sweep_segments(
    phase: str,
    input_name: str,
    amplitude: float,
    period_s: float,
    cycles: int,
    waveform: str,
) -> list[Segment]:
    """One input swept 0 -> +amplitude -> -amplitude -> 0, ``cycles`` times, all in phase ``phase``.

    ``waveform="triangle"``: linear ramps (quarter, half, quarter period), so the input is uniformly
    sampled, which suits gradient fits. ``waveform="sine"``: ``amplitude * sin(2 pi t / period)``.
    """
    if not isinstance(cycles, int) or isinstance(cycles, bool) or cycles < 1:
        raise ScheduleError(f"{phase} cycles", "an integer >= 1", repr(cycles))
    if not (math.isfinite(period_s) and period_s > 0):
        raise ScheduleError(f"{phase} period_s", "a period > 0 s", repr(period_s))
    if not math.isfinite(amplitude):
        raise ScheduleError(f"{phase} amplitude", "a finite amplitude", repr(amplitude))
    if waveform == "triangle":
        cycle = [
            Segment(phase, period_s / 4, {input_name: amplitude}),
            Segment(phase, period_s / 2, {input_name: -amplitude}),
            Segment(phase, period_s / 4, {input_name: 0.0}),
        ]
        return cycle * cycles
    if waveform == "sine":
        omega = 2.0 * math.pi / period_s

        def wave(tau: float) -> float:
            return amplitude * math.sin(omega * tau)

        return [Segment(phase, period_s * cycles, {input_name: wave})]
    raise ScheduleError(f"{phase} waveform", "'triangle' or 'sine'", repr(waveform))


def _test(
    phase: str,
    input_name: str,
    amplitude: float,
    period_s: float,
    cycles: int,
    sample_rate: float,
    waveform: str,
    setup_s: float | None,
) -> Schedule:
    segments = setup_segments(sample_rate, setup_s)
    segments += sweep_segments(phase, input_name, amplitude, period_s, cycles, waveform)
    return Schedule.segments(segments, sample_rate, name=phase)


def bounce_schedule(
    amplitude_m: float = 0.05,
    period_s: float = DEFAULT_PERIOD_S,
    cycles: int = 1,
    sample_rate: float = DEFAULT_SAMPLE_RATE,
    waveform: str = "triangle",
    setup_s: float | None = None,
) -> Schedule:
    """Bounce (heave): set-up, then ``table_z`` 0 -> +A -> -A -> 0 (phase ``"bounce"``), table in position.

    Table up (+) moves the body away from the pads, so the wheels go into rebound.
    """
    return _test("bounce", "table_z", amplitude_m, period_s, cycles, sample_rate, waveform, setup_s)


def roll_schedule(
    amplitude_rad: float = math.radians(3.0),
    period_s: float = DEFAULT_PERIOD_S,
    cycles: int = 1,
    sample_rate: float = DEFAULT_SAMPLE_RATE,
    waveform: str = "triangle",
    setup_s: float | None = None,
) -> Schedule:
    """Roll: set-up, then ``table_roll`` 0 -> +A -> -A -> 0 (phase ``"roll"``, + left side up).

    Bounce and pitch are held in position at the set-up pose for now, so the axle loads are not
    held constant during the roll. Constant axle load control (bounce and pitch force-controlled
    through the rig's control matrix) comes in a later issue; then this schedule will switch to it.
    """
    return _test("roll", "table_roll", amplitude_rad, period_s, cycles, sample_rate, waveform, setup_s)


def steering_schedule(
    amplitude_rad: float = math.radians(180.0),
    period_s: float = DEFAULT_PERIOD_S,
    cycles: int = 1,
    sample_rate: float = DEFAULT_SAMPLE_RATE,
    waveform: str = "triangle",
    setup_s: float | None = None,
) -> Schedule:
    """Steering: set-up, then ``handwheel_angle`` 0 -> +A -> -A -> 0 (phase ``"steering"``, + left), table held."""
    return _test(
        "steering", "handwheel_angle", amplitude_rad, period_s, cycles, sample_rate, waveform, setup_s
    )
