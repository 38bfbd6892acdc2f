"""Unit strings as measurement files write them, converted to SI and between each other.

A unit is parsed into a factor and a shift to SI (``si = value * factor + shift``; the shift is
non-zero only for degC and degF) and a dimension (exponents of length, angle, force, time and
temperature; angle counts as a dimension so that a toe in mm is an error, not a silent 1:1). The
strings physical rigs and their software write are accepted as they come: case variants (``Deg``,
``MM``), plurals (``degs``), products written ``N.m``, ``N*m``, ``N·m``, ``N m`` or ``Nm``, quotients
(``N/mm``, ``deg/kN``, ``deg/100Nm``), powers (``m^2``, ``s^-1``) and brackets (``[mm]``, ``(deg)``).

Nothing is guessed: an unknown unit, or one that could mean two things (``nm``: nanometre or
newton metre?), raises :class:`UnitError` naming the channel it belongs to.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from functools import lru_cache

from ..errors import KcrigError

__all__ = ["DIMENSIONS", "Unit", "UnitError", "conversion", "known_units", "parse_unit"]

DIMENSIONS = ("length", "angle", "force", "time", "temperature")
"""The base dimensions a unit's exponents refer to, in order."""

_Dim = tuple[int, int, int, int, int]
_NONE: _Dim = (0, 0, 0, 0, 0)
_LENGTH: _Dim = (1, 0, 0, 0, 0)
_ANGLE: _Dim = (0, 1, 0, 0, 0)
_FORCE: _Dim = (0, 0, 1, 0, 0)
_TIME: _Dim = (0, 0, 0, 1, 0)
_TEMPERATURE: _Dim = (0, 0, 0, 0, 1)
_MOMENT: _Dim = (1, 0, 1, 0, 0)
_FREQUENCY: _Dim = (0, 0, 0, -1, 0)


class UnitError(KcrigError, ValueError):
    """A unit that cannot be used: not known, ambiguous, or of another kind than needed.

    Fields: ``unit`` (the text as found), ``channel`` (the measured channel it belongs to, '' when
    none), ``expected`` and ``got`` (plain text) and ``source`` (the file or map it was read from,
    '' when not known). The message reads ``<source>: channel '<channel>': unit '<unit>': expected
    <expected>, got <got>``.
    """

    _fields = ("unit", "channel", "expected", "got", "source")

    def __init__(self, unit: str, channel: str, expected: str, got: str, source: str = "") -> None:
        self.unit = unit
        self.channel = channel
        self.expected = expected
        self.got = got
        self.source = str(source)
        super().__init__(self._format())

    def _format(self) -> str:
        head = f"{self.source}: " if self.source else ""
        if self.channel:
            head += f"channel '{self.channel}': "
        return f"{head}unit {self.unit!r}: expected {self.expected}, got {self.got}"

    def __str__(self) -> str:
        return self._format()


@dataclass(frozen=True)
class Unit:
    """A parsed unit: ``si = value * factor + shift``, of dimension ``dimension`` (see :data:`DIMENSIONS`)."""

    text: str
    factor: float
    shift: float
    dimension: _Dim

    @property
    def kind(self) -> str:
        """The dimension in words (``length``, ``force*length``, ``angle/force``, ``none``)."""
        return _dimension_text(self.dimension)


# The atoms: text -> (factor to SI, shift, dimension). Prefixed forms are listed one by one (no prefix
# parsing): "mm" is a millimetre, "Nm" a newton metre, and "nm" is refused (_AMBIGUOUS), which a
# general prefix rule would get wrong.
_DEG = math.pi / 180.0
_ATOMS: dict[str, tuple[float, float, _Dim]] = {
    # length
    "m": (1.0, 0.0, _LENGTH),
    "mm": (1e-3, 0.0, _LENGTH),
    "cm": (1e-2, 0.0, _LENGTH),
    "km": (1e3, 0.0, _LENGTH),
    "um": (1e-6, 0.0, _LENGTH),
    "µm": (1e-6, 0.0, _LENGTH),
    "micron": (1e-6, 0.0, _LENGTH),
    "in": (0.0254, 0.0, _LENGTH),
    "inch": (0.0254, 0.0, _LENGTH),
    "ft": (0.3048, 0.0, _LENGTH),
    # angle
    "rad": (1.0, 0.0, _ANGLE),
    "rads": (1.0, 0.0, _ANGLE),
    "radian": (1.0, 0.0, _ANGLE),
    "radians": (1.0, 0.0, _ANGLE),
    "mrad": (1e-3, 0.0, _ANGLE),
    "deg": (_DEG, 0.0, _ANGLE),
    "degs": (_DEG, 0.0, _ANGLE),
    "degree": (_DEG, 0.0, _ANGLE),
    "degrees": (_DEG, 0.0, _ANGLE),
    "°": (_DEG, 0.0, _ANGLE),
    "arcmin": (_DEG / 60.0, 0.0, _ANGLE),
    "rev": (2.0 * math.pi, 0.0, _ANGLE),
    # force
    "N": (1.0, 0.0, _FORCE),
    "kN": (1e3, 0.0, _FORCE),
    "daN": (10.0, 0.0, _FORCE),
    "lbf": (4.4482216152605, 0.0, _FORCE),
    # moment (also as a product, N.m)
    "Nm": (1.0, 0.0, _MOMENT),
    "kNm": (1e3, 0.0, _MOMENT),
    "Nmm": (1e-3, 0.0, _MOMENT),
    # time and frequency
    "s": (1.0, 0.0, _TIME),
    "sec": (1.0, 0.0, _TIME),
    "secs": (1.0, 0.0, _TIME),
    "ms": (1e-3, 0.0, _TIME),
    "us": (1e-6, 0.0, _TIME),
    "µs": (1e-6, 0.0, _TIME),
    "min": (60.0, 0.0, _TIME),
    "h": (3600.0, 0.0, _TIME),
    "Hz": (1.0, 0.0, _FREQUENCY),
    "kHz": (1e3, 0.0, _FREQUENCY),
    # temperature (absolute: degC and degF shift)
    "K": (1.0, 0.0, _TEMPERATURE),
    "degC": (1.0, 273.15, _TEMPERATURE),
    "°C": (1.0, 273.15, _TEMPERATURE),
    "deg C": (1.0, 273.15, _TEMPERATURE),
    "celsius": (1.0, 273.15, _TEMPERATURE),
    "degF": (5.0 / 9.0, 273.15 - 32.0 * 5.0 / 9.0, _TEMPERATURE),
    "°F": (5.0 / 9.0, 273.15 - 32.0 * 5.0 / 9.0, _TEMPERATURE),
    # no dimension
    "-": (1.0, 0.0, _NONE),
    "1": (1.0, 0.0, _NONE),
    "none": (1.0, 0.0, _NONE),
    "ratio": (1.0, 0.0, _NONE),
    "%": (1e-2, 0.0, _NONE),
    "percent": (1e-2, 0.0, _NONE),
}

_AMBIGUOUS = {"nm": "N.m (Nm) or nm (nanometre); write N.m"}
"""Texts that could name two units: refused, with what to write instead (``NM`` or ``Nm`` is N.m)."""

_NUMBER = re.compile(r"^([0-9]+(?:\.[0-9]+)?(?:[eE][+-]?[0-9]+)?)\s*(.*)$")
_POWER = re.compile(r"^(.+?)\^?([+-]?[0-9]+)$")
_PRODUCT = re.compile(r"\s*[.*·⋅ ]\s*")


@lru_cache(maxsize=1)
def _folded_atoms() -> dict[str, str]:
    """Atom text without case -> the atom, for the atoms whose folded text is not shared."""
    folded: dict[str, list[str]] = {}
    for text in _ATOMS:
        folded.setdefault(text.casefold(), []).append(text)
    return {key: texts[0] for key, texts in folded.items() if len(texts) == 1}


def known_units() -> tuple[str, ...]:
    """The unit atoms this module knows (products, quotients and powers of them are understood too)."""
    return tuple(_ATOMS)


def _dimension_text(dim: _Dim) -> str:
    up = [f"{name}^{e}" if e != 1 else name for name, e in zip(DIMENSIONS, dim) if e > 0]
    down = [f"{name}^{-e}" if e != -1 else name for name, e in zip(DIMENSIONS, dim) if e < 0]
    text = "*".join(up) or ("1" if down else "none")
    if len(down) > 1:
        return f"{text}/({'*'.join(down)})"
    return text + ("/" + down[0] if down else "")


def _atom(text: str, whole: str, channel: str) -> tuple[float, float, _Dim]:
    if text in _ATOMS:
        return _ATOMS[text]
    if text in _AMBIGUOUS:
        raise UnitError(whole, channel, "a unit that means one thing", f"{text!r}, which could be {_AMBIGUOUS[text]}")
    name = _folded_atoms().get(text.casefold())
    if name is None:
        raise UnitError(
            whole,
            channel,
            "a known unit (e.g. mm, m, deg, rad, N, kN, N.m, kN.m, N/mm, deg/kN, s, ms, Hz, %, degC, -; "
            "see kcengine.correlation.units.known_units())",
            f"{text!r}, which is not one",
        )
    return _ATOMS[name]


def _term(text: str, whole: str, channel: str) -> tuple[float, _Dim]:
    """A product of atoms (each possibly with a power), with an optional leading number (``100Nm``)."""
    factor = 1.0
    match = _NUMBER.match(text)
    if match:
        factor = float(match.group(1))
        text = match.group(2)
        if not text:
            return factor, _NONE
    dim = list(_NONE)
    for part in _PRODUCT.split(text.strip()):
        if not part:
            raise UnitError(whole, channel, "a unit such as N.m (no empty factor)", repr(whole))
        power = 1
        if part not in _ATOMS and part.casefold() not in _folded_atoms():
            pm = _POWER.match(part)
            if pm and pm.group(1) != part:
                part, power = pm.group(1), int(pm.group(2))
        atom_factor, shift, atom_dim = _atom(part, whole, channel)
        if shift:
            raise UnitError(whole, channel, "degC or degF on its own (an absolute temperature)", repr(whole))
        factor *= atom_factor**power
        dim = [d + power * e for d, e in zip(dim, atom_dim)]
    return factor, (dim[0], dim[1], dim[2], dim[3], dim[4])


def _strip(text: str) -> str:
    text = " ".join(text.split())
    while len(text) >= 2 and (text[0], text[-1]) in (("[", "]"), ("(", ")"), ("{", "}")):
        text = text[1:-1].strip()
    return text


@lru_cache(maxsize=512)
def _parse(text: str, channel: str) -> Unit:
    clean = _strip(text)
    if clean in _ATOMS or clean in _AMBIGUOUS or clean.casefold() in _folded_atoms():
        factor, shift, dim = _atom(clean, text, channel)
        return Unit(text, factor, shift, dim)
    if clean == "":
        raise UnitError(text, channel, "a unit ('-' for none)", "an empty text")
    parts = clean.split("/")
    if len(parts) > 2:
        raise UnitError(text, channel, "at most one '/' (write deg/kN.m, not deg/kN/m)", repr(text))
    factor, dim = _term(parts[0], text, channel) if parts[0].strip() != "1" else (1.0, _NONE)
    if len(parts) == 2:
        if not parts[1].strip():
            raise UnitError(text, channel, "a unit after '/'", repr(text))
        den_factor, den_dim = _term(parts[1], text, channel)
        factor /= den_factor
        dim = tuple(a - b for a, b in zip(dim, den_dim))  # type: ignore[assignment]
    return Unit(text, factor, 0.0, dim)


def parse_unit(text: str, channel: str = "", source: str = "") -> Unit:
    """The :class:`Unit` a text names; :class:`UnitError` naming ``channel`` (and ``source``) if none."""
    if not isinstance(text, str):
        raise UnitError(str(text), channel, "a unit as text", type(text).__name__, source)
    try:
        return _parse(text, channel)
    except UnitError as exc:
        if not source:
            raise
        raise UnitError(exc.unit, exc.channel, exc.expected, exc.got, source) from None


def conversion(
    from_unit: str | Unit, to_unit: str | Unit, channel: str = "", source: str = ""
) -> tuple[float, float]:
    """``(scale, shift)`` with ``value_in_to = value_in_from * scale + shift``.

    :class:`UnitError` naming ``channel`` when either unit is unknown or the two are of different
    kinds (mm to deg).
    """
    a = from_unit if isinstance(from_unit, Unit) else parse_unit(from_unit, channel, source)
    b = to_unit if isinstance(to_unit, Unit) else parse_unit(to_unit, channel, source)
    if a.dimension != b.dimension:
        raise UnitError(
            a.text,
            channel,
            f"a unit of {b.kind} (convertible to {b.text!r})",
            f"a unit of {a.kind}",
            source,
        )
    scale = a.factor / b.factor
    return scale, (a.shift - b.shift) / b.factor
