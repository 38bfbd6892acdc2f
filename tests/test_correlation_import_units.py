"""Unit strings of measurement files: factors to SI against constants written out here, the
spellings rigs use, and the errors (unknown, ambiguous, of another kind) naming the channel."""

from __future__ import annotations

import math
import pickle

import pytest

from kcengine.correlation.units import UnitError, conversion, known_units, parse_unit
from kcengine.errors import KcrigError

DEG = math.pi / 180.0  # written out here, not taken from the module under test

# text -> (SI factor, SI shift, kind)
CASES = {
    "mm": (0.001, 0.0, "length"),
    "m": (1.0, 0.0, "length"),
    "[mm]": (0.001, 0.0, "length"),
    "(m)": (1.0, 0.0, "length"),
    "MM": (0.001, 0.0, "length"),
    "deg": (DEG, 0.0, "angle"),
    "Deg": (DEG, 0.0, "angle"),
    "DEG": (DEG, 0.0, "angle"),
    "degs": (DEG, 0.0, "angle"),
    "degrees": (DEG, 0.0, "angle"),
    "°": (DEG, 0.0, "angle"),
    "rad": (1.0, 0.0, "angle"),
    "mrad": (0.001, 0.0, "angle"),
    "N": (1.0, 0.0, "force"),
    "kN": (1000.0, 0.0, "force"),
    "Nm": (1.0, 0.0, "length*force"),
    "N.m": (1.0, 0.0, "length*force"),
    "N*m": (1.0, 0.0, "length*force"),
    "N·m": (1.0, 0.0, "length*force"),
    "N m": (1.0, 0.0, "length*force"),
    "NM": (1.0, 0.0, "length*force"),
    "kNm": (1000.0, 0.0, "length*force"),
    "kN.m": (1000.0, 0.0, "length*force"),
    "Nmm": (0.001, 0.0, "length*force"),
    "N/mm": (1000.0, 0.0, "force/length"),
    "N/m": (1.0, 0.0, "force/length"),
    "deg/kN": (DEG / 1000.0, 0.0, "angle/force"),
    "mm/kN": (1e-6, 0.0, "length/force"),
    "deg/m": (DEG, 0.0, "angle/length"),
    "Nm/deg": (1.0 / DEG, 0.0, "length*force/angle"),
    "deg/100Nm": (DEG / 100.0, 0.0, "angle/(length*force)"),
    "deg/deg": (1.0, 0.0, "none"),
    "s": (1.0, 0.0, "time"),
    "ms": (0.001, 0.0, "time"),
    "Hz": (1.0, 0.0, "1/time"),
    "1/s": (1.0, 0.0, "1/time"),
    "s^-1": (1.0, 0.0, "1/time"),
    "m^2": (1.0, 0.0, "length^2"),
    "mm2": (1e-6, 0.0, "length^2"),
    "%": (0.01, 0.0, "none"),
    "-": (1.0, 0.0, "none"),
    "degC": (1.0, 273.15, "temperature"),
    "°C": (1.0, 273.15, "temperature"),
    "K": (1.0, 0.0, "temperature"),
}


@pytest.mark.parametrize("text", sorted(CASES))
def test_each_spelling_has_its_si_factor(text):
    factor, shift, kind = CASES[text]
    unit = parse_unit(text)
    assert unit.factor == pytest.approx(factor, rel=1e-15)
    assert unit.shift == pytest.approx(shift, abs=1e-12)
    assert unit.kind == kind
    assert unit.text == text


def test_conversions_between_engineering_units():
    assert conversion("m", "mm") == pytest.approx((1000.0, 0.0))
    assert conversion("rad", "deg") == pytest.approx((180.0 / math.pi, 0.0))
    assert conversion("kN", "N") == pytest.approx((1000.0, 0.0))
    assert conversion("kN.m", "N.m") == pytest.approx((1000.0, 0.0))
    assert conversion("Nm", "N.m") == (1.0, 0.0)
    assert conversion("rad/N", "deg/kN") == pytest.approx((180.0 / math.pi * 1000.0, 0.0))
    assert conversion("degC", "K") == pytest.approx((1.0, 273.15))
    scale, shift = conversion("degF", "degC")
    assert 212.0 * scale + shift == pytest.approx(100.0)
    assert 32.0 * scale + shift == pytest.approx(0.0, abs=1e-12)
    assert conversion("ms", "s") == pytest.approx((0.001, 0.0))
    assert conversion("%", "-") == pytest.approx((0.01, 0.0))


def test_every_kcrig_channel_unit_is_understood():
    from kcengine import CHANNELS

    for ch in CHANNELS:
        parse_unit(ch.unit, ch.name)


def test_an_unknown_unit_names_its_channel():
    with pytest.raises(UnitError) as info:
        parse_unit("furlong", "FrontLHwheeltoeindeg", "rig.csv")
    err = info.value
    assert (err.unit, err.channel, err.source) == ("furlong", "FrontLHwheeltoeindeg", "rig.csv")
    assert "channel 'FrontLHwheeltoeindeg'" in str(err) and "'furlong'" in str(err) and "rig.csv" in str(err)
    assert isinstance(err, KcrigError) and isinstance(err, ValueError)


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ("nm", "nanometre"),  # N.m or nanometre: never guessed
        ("", "empty"),
        ("deg/kN/m", "at most one '/'"),
        ("N/", "after '/'"),
        ("degC/s", "absolute temperature"),
        ("N..m", "empty factor"),
        ("Volt", "not one"),
    ],
)
def test_unusable_units_are_refused(text, says):
    with pytest.raises(UnitError, match="channel 'X'") as info:
        parse_unit(text, "X")
    assert says in str(info.value)


def test_a_unit_of_another_kind_is_refused_with_both_kinds():
    with pytest.raises(UnitError) as info:
        conversion("mm", "deg", "FrontLHwheeltoeindeg")
    text = str(info.value)
    assert "FrontLHwheeltoeindeg" in text and "angle" in text and "length" in text


def test_the_error_pickles_with_its_fields():
    err = UnitError("furlong", "ch", "a known unit", "'furlong'", "f.csv")
    back = pickle.loads(pickle.dumps(err))
    assert (back.unit, back.channel, back.expected, back.got, back.source) == (
        "furlong", "ch", "a known unit", "'furlong'", "f.csv"
    )
    assert str(back) == str(err)


def test_known_units_list_the_atoms():
    atoms = known_units()
    for text in ("mm", "deg", "N", "Nm", "s", "Hz", "%", "degC", "-"):
        assert text in atoms
