"""A K&C test: a row of the Tests sheet as a :class:`KCTest`, validated and frozen on construction.

::

    from kcengine import CreateKCTest

    test = CreateKCTest("1.1")                  # lateral compliance, in phase
    longer = test.replace(cycles=2)             # a new, validated test; the old one is unchanged

A bad value raises :class:`TestSpecError` naming the cell when the value came from the workbook, or
the column when it was given to :meth:`KCTest.replace`. Amplitudes relative to set-up values (code
``FZS``: a fraction of each corner's static tyre load; ``MMTF``/``MMTR``/``MMWB``: body motion across a
track or the wheelbase) are resolved with the :class:`SetupValues` of a set-up run when the test is
planned (:mod:`kcengine.plan.testplan`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from ..errors import KcrigError
from ..variables import VariableCatalog, default_catalog
from .layout import (
    _PAD_AXIS,
    _RESERVED_PHASES,
    _STEERING_MODE,
    _TABLE_DOF,
    AMPLITUDE_CODES,
    COLUMNS,
    CORNERS,
    EXCITATIONS,
    AmplitudeCode,
    Excitation,
    TestSpecError,
    _blank,
    _fmt,
    _safe_text,
    _show,
    _whole,
)

__all__ = ["KCTest", "SetupValues"]


def _col(key: str) -> Any:
    spec = COLUMNS[key]
    return field(default=spec.default, metadata={"unit": spec.unit, "column": spec.heading})


# ---------------------------------------------------------------------------------------------- set-up values
@dataclass(frozen=True)
class SetupValues:
    """Values measured at set-up that relative amplitudes refer to.

    ``fz``: static vertical pad load per corner (N, ``{c}.Fz_setup``); ``wc_x``/``wc_y``: wheel-centre
    position per corner in vehicle axes at set-up (m, ``{c}.wc_x_setup``/``wc_y_setup``), None when
    not known.
    """

    fz: Mapping[str, float]
    wc_x: Mapping[str, float] | None = None
    wc_y: Mapping[str, float] | None = None

    def _need_geometry(self, what: str) -> tuple[Mapping[str, float], Mapping[str, float]]:
        if self.wc_x is None or self.wc_y is None:
            raise KcrigError(
                f"SetupValues: the {what} needs the set-up wheel-centre positions; use SetupValues.from_result"
            )
        return self.wc_x, self.wc_y

    @property
    def front_track(self) -> float:
        """Wheel-centre y distance FL - FR at set-up (m)."""
        _, y = self._need_geometry("front track")
        return y["FL"] - y["FR"]

    @property
    def rear_track(self) -> float:
        """Wheel-centre y distance RL - RR at set-up (m)."""
        _, y = self._need_geometry("rear track")
        return y["RL"] - y["RR"]

    @property
    def wheelbase(self) -> float:
        """Mean front minus mean rear wheel-centre x at set-up (m)."""
        x, _ = self._need_geometry("wheelbase")
        return 0.5 * (x["FL"] + x["FR"]) - 0.5 * (x["RL"] + x["RR"])

    def reference(self, name: str, corner: str | None) -> float:
        """The factor an amplitude code's reference stands for (see :class:`AmplitudeCode`)."""
        if name == "static_load":
            if corner is None:
                raise KcrigError("SetupValues.reference: static_load is a per-corner reference")
            return self.fz[corner]
        if name == "front_track":
            return 1.0 / self.front_track
        if name == "rear_track":
            return 1.0 / self.rear_track
        if name == "wheelbase":
            return 1.0 / self.wheelbase
        return 1.0


# ---------------------------------------------------------------------------------------------- the test
@dataclass(frozen=True)
class _Origin:
    """Where a KCTest was read: workbook, sheet, row and each field's cell and the value read there."""

    workbook: str
    sheet: str
    row: int
    cells: Mapping[str, tuple[str, Any]]
    defaults: tuple[str, ...] = ()  # keys whose cell was blank or whose column was absent


@dataclass(frozen=True)
class KCTest:
    """One K&C test: a row of the Tests sheet, one field per column (see ``COLUMNS`` for units).

    Validated on construction (against the variable table of the package; :meth:`validate` checks
    again against a given FMU's catalog) and frozen: :meth:`replace` gives a changed, validated copy.
    A bad value raises :class:`TestSpecError` naming the cell when the value came from the workbook,
    or the column when it was changed after reading. Units: those of the columns (s, Hz; the
    amplitude in the unit of its code). Corner order FL, FR, RL, RR.
    """

    __test__ = False  # not a pytest test class

    test_no: str = _col("test_no")
    sequence: int = _col("sequence")
    name: str = _col("name")
    cycle_time: float = _col("cycle_time")
    amplitude_description: str = _col("amplitude_description")
    amplitude_code: str = _col("amplitude_code")
    amplitude: float = _col("amplitude")
    excitation: str = _col("excitation")
    phase: str = _col("phase")
    weight_FL: float = _col("weight_FL")
    weight_FR: float = _col("weight_FR")
    weight_RL: float = _col("weight_RL")
    weight_RR: float = _col("weight_RR")
    waveform: str = _col("waveform")
    cycles: int = _col("cycles")
    sample_rate: float = _col("sample_rate")
    samples_per_loop: int = _col("samples_per_loop")
    hold_time: float = _col("hold_time")
    table_z_mode: int = _col("table_z_mode")
    table_roll_mode: int = _col("table_roll_mode")
    table_pitch_mode: int = _col("table_pitch_mode")
    ctrl_kind: int = _col("ctrl_kind")
    ctrl_z_FL: float = _col("ctrl_z_FL")
    ctrl_roll_FL: float = _col("ctrl_roll_FL")
    ctrl_pitch_FL: float = _col("ctrl_pitch_FL")
    ctrl_z_FR: float = _col("ctrl_z_FR")
    ctrl_roll_FR: float = _col("ctrl_roll_FR")
    ctrl_pitch_FR: float = _col("ctrl_pitch_FR")
    ctrl_z_RL: float = _col("ctrl_z_RL")
    ctrl_roll_RL: float = _col("ctrl_roll_RL")
    ctrl_pitch_RL: float = _col("ctrl_pitch_RL")
    ctrl_z_RR: float = _col("ctrl_z_RR")
    ctrl_roll_RR: float = _col("ctrl_roll_RR")
    ctrl_pitch_RR: float = _col("ctrl_pitch_RR")
    ctrl_quantity_FL: int = _col("ctrl_quantity_FL")
    ctrl_quantity_FR: int = _col("ctrl_quantity_FR")
    ctrl_quantity_RL: int = _col("ctrl_quantity_RL")
    ctrl_quantity_RR: int = _col("ctrl_quantity_RR")
    pad_x_mode_FL: int = _col("pad_x_mode_FL")
    pad_y_mode_FL: int = _col("pad_y_mode_FL")
    pad_yaw_mode_FL: int = _col("pad_yaw_mode_FL")
    pad_x_mode_FR: int = _col("pad_x_mode_FR")
    pad_y_mode_FR: int = _col("pad_y_mode_FR")
    pad_yaw_mode_FR: int = _col("pad_yaw_mode_FR")
    pad_x_mode_RL: int = _col("pad_x_mode_RL")
    pad_y_mode_RL: int = _col("pad_y_mode_RL")
    pad_yaw_mode_RL: int = _col("pad_yaw_mode_RL")
    pad_x_mode_RR: int = _col("pad_x_mode_RR")
    pad_y_mode_RR: int = _col("pad_y_mode_RR")
    pad_yaw_mode_RR: int = _col("pad_yaw_mode_RR")
    tyre_mode: int = _col("tyre_mode")
    steering_mode: int = _col("steering_mode")
    power_assist: bool = _col("power_assist")
    arb_connected_F: bool = _col("arb_connected_F")
    tie_rod_connected_FL: bool = _col("tie_rod_connected_FL")
    tie_rod_connected_FR: bool = _col("tie_rod_connected_FR")
    brake_on_FL: bool = _col("brake_on_FL")
    brake_on_FR: bool = _col("brake_on_FR")
    brake_on_RL: bool = _col("brake_on_RL")
    brake_on_RR: bool = _col("brake_on_RR")

    _origin: _Origin | None = field(default=None, repr=False, compare=False, kw_only=True)

    def __post_init__(self) -> None:
        self.validate()

    def replace(self, **changes: Any) -> KCTest:
        """A copy with ``changes`` (field name -> value), validated; raises :class:`TestSpecError`."""
        unknown = [k for k in changes if k not in COLUMNS]
        if unknown:
            raise TestSpecError(
                None, None, None, "a KCTest field (a column key of columns.csv)", repr(unknown[0]),
                test_no=_safe_text(self.test_no),
            )
        return dataclasses.replace(self, **changes)

    def spec_values(self) -> dict[str, Any]:
        """Column key -> value of every field: what a result carries (metadata ``test_spec``) so that
        its metrics, plots and reports rebuild the test with :meth:`from_result`, without the workbook."""
        return {key: getattr(self, key) for key in COLUMNS}

    @classmethod
    def from_result(cls, result: Any) -> KCTest:
        """The test a result was run from, rebuilt from its metadata ``test_spec`` (written by every
        single-test run since results carry it). Raises :class:`KcrigError` naming the result's test
        when it has none (a chained sequence, or a result file written before)."""
        metadata = getattr(result, "metadata", {}) or {}
        spec = metadata.get("test_spec")
        if not isinstance(spec, Mapping):
            label = metadata.get("test_no") or metadata.get("schedule") or "the result"
            raise KcrigError(
                f"{label}: the result carries no test_spec (a chained sequence, or a file written before "
                "results carried their test); give the test (KCTest) with it"
            )
        return cls.from_values({k: v for k, v in spec.items() if k in COLUMNS})

    @property
    def defaults_used(self) -> dict[str, Any]:
        """Column heading -> default value of each field whose cell was blank (or whose column the
        sheet lacks) and so took the default the Columns sheet documents; empty when not read."""
        if self._origin is None:
            return {}
        return {COLUMNS[k].heading: getattr(self, k) for k in self._origin.defaults}

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_values(
        cls,
        values: Mapping[str, Any],
        *,
        sheet: str | None = None,
        row: int | None = None,
        workbook: str | None = None,
        cells: Mapping[str, str] | None = None,
    ) -> KCTest:
        """A validated test from raw values by column key (cell values or CSV texts).

        A missing or blank value takes its column's default (recorded in :attr:`defaults_used`); a
        required column (no default) left blank is an error, and so is a blank amplitude for a test
        with an excitation. Each value is converted and checked against its column; a bad one raises
        :class:`TestSpecError` naming ``sheet``, ``row`` and the column (and the cell, when ``cells``
        maps keys to cell addresses).
        """
        unknown = [k for k in values if k not in COLUMNS]
        if unknown:
            raise TestSpecError(
                sheet, row, unknown[0], "a column key of columns.csv", repr(unknown[0]), workbook=workbook
            )
        parsed: dict[str, Any] = {}
        defaults: list[str] = []
        test_no = None
        for key, spec in COLUMNS.items():
            raw = values.get(key)
            if _blank(raw):
                defaults.append(key)
            try:
                parsed[key] = spec.parse(raw)
            except ValueError as exc:
                raise TestSpecError(
                    sheet,
                    row,
                    spec.heading,
                    str(exc),
                    _show(raw),
                    workbook=workbook,
                    cell=(cells or {}).get(key),
                    test_no=test_no,
                ) from None
            if key == "test_no":
                test_no = parsed[key]
        if "amplitude" in defaults and parsed["excitation"] != "none":
            # A blank amplitude would run a zero sweep: it is required whenever something is swept.
            spec = COLUMNS["amplitude"]
            raise TestSpecError(
                sheet,
                row,
                spec.heading,
                f"an amplitude for excitation {parsed['excitation']} ({spec.describe_allowed()}; "
                "required when the excitation is not none)",
                "a blank cell" if "amplitude" in values else "no such column",
                workbook=workbook,
                cell=(cells or {}).get("amplitude"),
                test_no=test_no,
            )
        origin = None
        if sheet is not None and row is not None:
            cell_of = cells or {}
            origin = _Origin(
                workbook or "",
                sheet,
                row,
                {k: (cell_of.get(k, ""), v) for k, v in parsed.items()},
                tuple(defaults),
            )
        return cls(**parsed, _origin=origin)

    # ------------------------------------------------------------------ helpers
    def weight(self, corner: str) -> float:
        return getattr(self, f"weight_{corner}")

    def loaded_corners(self) -> tuple[str, ...]:
        """Corners with a nonzero weight (the corners a pad or hub excitation acts on)."""
        return tuple(c for c in CORNERS if self.weight(c) != 0)

    @property
    def per_loop(self) -> bool:
        """True when the test samples per loop (``samples_per_loop`` > 0) rather than at a rate."""
        return self.samples_per_loop > 0

    @property
    def rate(self) -> float:
        """The run's sample rate (Hz): ``samples_per_loop / cycle_time`` per loop, else ``sample_rate``."""
        return self.samples_per_loop / self.cycle_time if self.per_loop else self.sample_rate

    @property
    def hold_duration(self) -> float:
        """The hold phase's length (s): ``hold_time``, rounded up to whole samples when sampling per
        loop (the loop rate seldom divides a hold time typed in seconds)."""
        if not self.per_loop:
            return self.hold_time
        return math.ceil(self.hold_time * self.rate - 1e-9) / self.rate

    @property
    def code(self) -> AmplitudeCode:
        return AMPLITUDE_CODES[self.amplitude_code]

    @property
    def needs_setup_values(self) -> bool:
        """True when the amplitude code refers to a set-up value (static load, track, wheelbase)."""
        return self.amplitude_code in AMPLITUDE_CODES and bool(self.code.reference)

    def _error(self, key: str, expected: str, got: Any) -> TestSpecError:
        """An error about field ``key``: naming its cell when the value is still the one read there."""
        spec = COLUMNS[key]
        value = getattr(self, key)
        got_text = got if isinstance(got, str) else _show(got)
        origin = self._origin
        if origin is not None:
            cell, read = origin.cells.get(key, ("", None))
            same = read == value and type(read) is type(value)
            if same:
                return TestSpecError(
                    origin.sheet,
                    origin.row,
                    spec.heading,
                    expected,
                    got_text,
                    workbook=origin.workbook or None,
                    cell=cell or None,
                    test_no=self.test_no,
                )
            return TestSpecError(
                None,
                None,
                spec.heading,
                expected,
                got_text + f" (set on the KCTest after reading row {origin.row} of sheet '{origin.sheet}')",
                workbook=origin.workbook or None,
                test_no=_safe_text(self.test_no),
            )
        return TestSpecError(None, None, spec.heading, expected, got_text, test_no=_safe_text(self.test_no))

    # ------------------------------------------------------------------ validation
    def problems(self, catalog: VariableCatalog | None = None) -> list[TestSpecError]:
        """Every problem of this test, in column order of the first field concerned (empty: valid).

        ``catalog``: the FMU variables whose ranges absolute amplitudes are checked against
        (default: :func:`kcengine.variables.default_catalog`).
        """
        errors: list[TestSpecError] = []
        bad: set[str] = set()
        for key, spec in COLUMNS.items():
            value = getattr(self, key)
            problem = spec.check(value)
            if problem is not None:
                errors.append(self._error(key, problem, value))
                bad.add(key)
        if bad:
            return errors  # the cross-column rules assume well-typed fields
        errors.extend(self._rule_errors(catalog))
        return errors

    def validate(self, catalog: VariableCatalog | None = None) -> KCTest:
        """Raise the first :class:`TestSpecError` of :meth:`problems`; return the test when valid."""
        errors = self.problems(catalog)
        if errors:
            errors[0].problems = tuple(errors)  # all of them, for a caller that lists every one
            raise errors[0]
        return self

    def _rule_errors(self, catalog: VariableCatalog | None) -> list[TestSpecError]:
        out: list[TestSpecError] = []
        exc = EXCITATIONS[self.excitation]
        code = self.code
        first = int(self.test_no.split(".")[0])
        if self.sequence != first:
            out.append(
                self._error(
                    "sequence", f"{first}, the first field of test number {self.test_no}", self.sequence
                )
            )
        # amplitude code against the excitation
        if exc.name == "none":
            if code.quantity != "none":
                out.append(
                    self._error("amplitude_code", "NONE for a set-up test (excitation none)", code.code)
                )
            if self.phase not in ("", "setup"):
                out.append(
                    self._error("phase", "blank or setup for a set-up test (excitation none)", self.phase)
                )
        else:
            if code.quantity != exc.quantity:
                fits = [
                    c.code
                    for c in AMPLITUDE_CODES.values()
                    if c.quantity == exc.quantity and (not c.applies_to or exc.name in c.applies_to)
                ]
                out.append(
                    self._error(
                        "amplitude_code",
                        f"a {exc.quantity} code for excitation {exc.name} ({', '.join(fits)})",
                        f"{code.code} (a {code.quantity} code)",
                    )
                )
            elif code.applies_to and exc.name not in code.applies_to:
                out.append(
                    self._error(
                        "amplitude_code",
                        f"a code that applies to {exc.name} ({code.code} applies to {', '.join(code.applies_to)})",
                        code.code,
                    )
                )
            if self.phase == "":
                out.append(
                    self._error("phase", "a phase name for the sweep (e.g. bounce, roll, lateral)", "")
                )
            elif self.phase in _RESERVED_PHASES:
                out.append(self._error("phase", "a name other than setup and hold", self.phase))
        # corner weights
        if exc.per_corner:
            if not self.loaded_corners():
                out.append(
                    self._error(
                        "weight_FL",
                        f"a nonzero weight at one corner at least for {exc.name}",
                        "0 at every corner",
                    )
                )
        else:
            for c in CORNERS:
                if self.weight(c) != 0:
                    out.append(
                        self._error(
                            f"weight_{c}",
                            f"0 (corner weights apply to pad, hub and wheel_travel excitations, not {exc.name})",
                            self.weight(c),
                        )
                    )
        # pad modes, brakes, tyre mode
        if exc.name in _PAD_AXIS:
            mode_key, mode, tyre_modes = _PAD_AXIS[exc.name]
            meaning = dict(COLUMNS[f"{mode_key}_FL"].allowed)[mode]
            for c in self.loaded_corners():
                if getattr(self, f"{mode_key}_{c}") != mode:
                    out.append(
                        self._error(
                            f"{mode_key}_{c}",
                            f"{mode} ({meaning}) for excitation {exc.name} at {c}",
                            getattr(self, f"{mode_key}_{c}"),
                        )
                    )
                if exc.name == "pad_Fx" and not getattr(self, f"brake_on_{c}"):
                    out.append(
                        self._error(
                            f"brake_on_{c}",
                            f"1 (on) for excitation pad_Fx at {c} (a released wheel rolls "
                            "and carries no longitudinal pad force)",
                            getattr(self, f"brake_on_{c}"),
                        )
                    )
            if self.tyre_mode not in tyre_modes:
                names = dict(COLUMNS["tyre_mode"].allowed)
                out.append(
                    self._error(
                        "tyre_mode",
                        f"a tyre mode that carries {exc.name}: "
                        + ", ".join(f"{m} ({names[m]})" for m in tyre_modes),
                        self.tyre_mode,
                    )
                )
        if exc.name == "wheel_travel":
            out.extend(self._wheel_travel_errors())
        # table modes and control matrix
        if exc.name in _TABLE_DOF:
            dof = _TABLE_DOF[exc.name]
            if getattr(self, f"table_{dof}_mode") != 1:
                out.append(
                    self._error(
                        f"table_{dof}_mode",
                        f"1 (position) for excitation {exc.name}",
                        getattr(self, f"table_{dof}_mode"),
                    )
                )
        for dof in ("z", "roll", "pitch"):
            if getattr(self, f"table_{dof}_mode") == 2 and not any(
                getattr(self, f"ctrl_{dof}_{c}") != 0 for c in CORNERS
            ):
                out.append(
                    self._error(
                        f"table_{dof}_mode",
                        f"a nonzero control-matrix entry ({dof} column) "
                        f"for a controlled table {dof}, or mode 0 or 1",
                        2,
                    )
                )
        # steering
        if exc.name in _STEERING_MODE and self.steering_mode != _STEERING_MODE[exc.name]:
            want = _STEERING_MODE[exc.name]
            out.append(
                self._error(
                    "steering_mode",
                    f"{want} ({dict(COLUMNS['steering_mode'].allowed)[want]}) for excitation {exc.name}",
                    self.steering_mode,
                )
            )
        out.extend(self._timing_errors(exc))
        # absolute amplitudes within the FMU's input ranges
        if not out and not code.reference and exc.name != "none":
            out.extend(self.range_errors(self._amplitudes(None), catalog))
        return out

    def _timing_errors(self, exc: Excitation) -> list[TestSpecError]:
        """Sampling per loop or at a rate; set-up, cycles and hold in whole numbers of samples."""
        out: list[TestSpecError] = []
        n_loop = self.samples_per_loop
        if n_loop:
            if exc.name == "none":
                return [
                    self._error(
                        "samples_per_loop", "0 for a set-up test (excitation none has no loop)", n_loop
                    )
                ]
            if n_loop % 4:
                out.append(
                    self._error(
                        "samples_per_loop",
                        "a multiple of 4, so that samples fall on the +A and -A points of each loop, or 0",
                        n_loop,
                    )
                )
            return out  # the rate makes cycles whole; the hold is rounded up to whole samples
        rate = self.sample_rate
        if exc.name == "none":
            n = self.cycle_time * rate
            if not _whole(n) or round(n) < 3:
                out.append(
                    self._error(
                        "cycle_time",
                        f"a set-up length of a whole number >= 3 of samples at {_fmt(rate)} Hz",
                        f"{_fmt(self.cycle_time)} s ({n:.6g} samples)",
                    )
                )
            return out
        n = self.cycle_time * self.cycles * rate
        if not _whole(n):
            out.append(
                self._error(
                    "cycle_time",
                    f"cycles x cycle time a whole number of samples at {_fmt(rate)} Hz",
                    f"{_fmt(self.cycle_time)} s ({n:.6g} samples)",
                )
            )
        n = self.hold_time * rate
        if not _whole(n):
            out.append(
                self._error(
                    "hold_time",
                    f"a whole number of samples at {_fmt(rate)} Hz",
                    f"{_fmt(self.hold_time)} s ({n:.6g} samples)",
                )
            )
        return out

    def _wheel_travel_errors(self) -> list[TestSpecError]:
        """A wheel-travel excitation needs travel control at each loaded corner, fed to a controlled DOF."""
        out: list[TestSpecError] = []
        for c in self.loaded_corners():
            if getattr(self, f"ctrl_quantity_{c}") != 1:
                out.append(
                    self._error(
                        f"ctrl_quantity_{c}",
                        f"1 (travel) for excitation wheel_travel at {c}",
                        getattr(self, f"ctrl_quantity_{c}"),
                    )
                )
            fed = [
                dof
                for dof in ("z", "roll", "pitch")
                if getattr(self, f"table_{dof}_mode") == 2 and getattr(self, f"ctrl_{dof}_{c}") != 0
            ]
            if not fed:
                out.append(
                    self._error(
                        f"ctrl_roll_{c}",
                        f"a nonzero control-matrix entry of {c} on a controlled table DOF (mode 2) for "
                        f"excitation wheel_travel at {c} (otherwise nothing moves the wheel)",
                        "none",
                    )
                )
        return out

    def range_errors(
        self,
        amplitudes: Mapping[str, float],
        catalog: VariableCatalog | None,
        detail: Callable[[str], str] | None = None,
    ) -> list[TestSpecError]:
        catalog = catalog if catalog is not None else default_catalog()
        if catalog is None:
            return []
        out = []
        for name, amp in amplitudes.items():
            var = catalog.get(name)
            if var is None:
                continue
            lo = var.min if var.min is not None else -math.inf
            hi = var.max if var.max is not None else math.inf
            if not (lo <= -abs(amp) and abs(amp) <= hi):
                how = detail(name) if detail else ""
                out.append(
                    self._error(
                        "amplitude",
                        f"an amplitude within the range of the FMU input {name}, [{_fmt(lo)}, {_fmt(hi)}] "
                        f"{var.unit}".rstrip(),
                        f"{_fmt(self.amplitude)} {self.code.unit}, +-{_fmt(abs(amp))} {var.unit} at {name}{how}",
                    )
                )
                break
        return out

    # ------------------------------------------------------------------ schedule
    def _amplitudes(self, setup: SetupValues | None) -> dict[str, float]:
        """FMU input -> signed SI amplitude of the excitation (corner weights applied)."""
        exc = EXCITATIONS[self.excitation]
        code = self.code
        if exc.name == "none":
            return {}
        if code.reference and setup is None:
            raise TestSpecError(
                None,
                None,
                COLUMNS["amplitude_code"].heading,
                "set-up values to resolve it: pass SetupValues (or the static loads) to schedule_of, "
                "or use run_test",
                f"{code.code} (relative to {code.reference.replace('_', ' ')})",
                test_no=self.test_no,
            )
        base = self.amplitude * code.to_si
        if exc.per_corner:
            return {
                exc.fmu_input.format(c=c): base
                * self.weight(c)
                * (setup.reference(code.reference, c) if setup is not None and code.reference else 1.0)
                for c in self.loaded_corners()
            }
        ref = setup.reference(code.reference, None) if setup is not None and code.reference else 1.0
        return {exc.fmu_input: base * ref}

    def amplitudes(self, setup: SetupValues | Mapping[str, float] | None = None) -> dict[str, float]:
        """The excitation's SI amplitude per FMU input (signed by the corner weights), resolved with
        ``setup`` (needed for codes relative to set-up values)."""
        return self._amplitudes(_setup_values(setup))

def _sampling_words(test: KCTest) -> str:
    """How ``test`` is sampled, for messages: ``" (1024 samples per 60 s loop)"`` or ``""``."""
    if not test.per_loop:
        return ""
    return f" ({test.samples_per_loop} samples per {_fmt(test.cycle_time)} s loop)"


def _setup_values(setup: SetupValues | Mapping[str, float] | None) -> SetupValues | None:
    if setup is None or isinstance(setup, SetupValues):
        return setup
    missing = [c for c in CORNERS if c not in setup]
    if missing:
        raise TestSpecError(
            None, None, None, "static loads for FL, FR, RL and RR (N)", f"no value for {', '.join(missing)}"
        )
    return SetupValues(fz={c: float(setup[c]) for c in CORNERS})


def _check_fields_match_columns() -> None:
    names = [f.name for f in dataclasses.fields(KCTest) if not f.name.startswith("_")]
    if names != list(COLUMNS):
        missing = [k for k in COLUMNS if k not in names]
        extra = [n for n in names if n not in COLUMNS]
        raise KcrigError(
            "kcengine.spec.kctest: KCTest's fields must be the columns of workbooks/src/columns.csv in order; "
            f"columns without a field: {missing}, fields without a column: {extra}"
        )


_check_fields_match_columns()
