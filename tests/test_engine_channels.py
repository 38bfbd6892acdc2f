"""The channel table (kcengine/channels.csv) against fmu/variables.csv and the FMUs."""

import math
from pathlib import Path

import pytest

from kcengine import CHANNELS, ChannelError, channel_table
from kcengine.channels import load_channel_table, parse_scale
from kcengine.variables import CORNERS, Variable, catalog_from_csv, catalog_from_model_description

REPO = Path(__file__).resolve().parents[1]
VARIABLES_CSV = REPO / "fmu" / "variables.csv"
EMPTY_FMU = REPO / "fmu" / "build" / "VirtualKCRigEmpty.fmu"

# channel unit -> (SI unit of the FMU variable, scale from SI to the channel unit)
UNIT_RULES = {
    "mm": ("m", 1000.0),
    "m": ("m", 1.0),
    "deg": ("rad", 180.0 / math.pi),
    "rad": ("rad", 1.0),
    "N": ("N", 1.0),
    "N.m": ("N.m", 1.0),
    "-": ("", 1.0),
}


@pytest.fixture(scope="module")
def variables():
    return catalog_from_csv(VARIABLES_CSV)


def test_numbers_and_names_unique_and_positive():
    numbers = [ch.number for ch in CHANNELS]
    assert len(set(numbers)) == len(numbers)
    assert min(numbers) >= 1
    for field in ("name", "rig_name", "fmu_variable"):
        values = [getattr(ch, field) for ch in CHANNELS]
        assert len(set(values)) == len(values), field


def test_every_channel_variable_exists_with_consistent_unit_and_scale(variables):
    for ch in CHANNELS:
        assert ch.fmu_variable in variables, (
            f"channel {ch.number} ({ch.name}): no FMU variable {ch.fmu_variable}"
        )
        var = variables[ch.fmu_variable]
        assert var.causality == "output", ch.name
        assert ch.unit in UNIT_RULES, f"channel {ch.number}: unit {ch.unit!r} has no rule"
        si_unit, scale = UNIT_RULES[ch.unit]
        assert var.unit in ((si_unit, "1") if si_unit == "" else (si_unit,)), (ch.name, var.unit)
        assert ch.scale == pytest.approx(scale, rel=1e-15), ch.name
        assert ch.kind == ("discrete" if var.variability == "discrete" else "continuous"), ch.name
        if ch.setup_variable:
            assert ch.setup_variable in variables, ch.name
            assert variables[ch.setup_variable].unit == var.unit, ch.name
            assert variables[ch.setup_variable].variability == "discrete", ch.name


def test_every_numeric_output_has_a_channel(variables):
    covered = {ch.fmu_variable for ch in CHANNELS}
    outputs = [v.name for v in variables.values() if v.causality == "output" and v.type != "String"]
    assert sorted(set(outputs) - covered) == []


def test_corner_layout_is_the_same_for_every_corner():
    fl = {ch.number: ch for ch in CHANNELS if ch.corner == "FL" and ch.number <= 29}
    assert fl and max(fl) <= 29
    for k, corner in enumerate(CORNERS):
        for number, ch in fl.items():
            other = CHANNELS.lookup(number + 30 * k)
            assert other.fmu_variable == ch.fmu_variable.replace("FL.", f"{corner}.", 1)
            assert other.name == ch.name.replace("FL ", f"{corner} ", 1)
            assert other.unit == ch.unit and other.scale == ch.scale
    # Front steering axis and strut: FL 151-159, FR the same layout + 10; bushing deflections: FL 171-180,
    # FR the same + 10, RL 191-195 and RR the same + 5; no other corner channels.
    for first, span, offset, left, right in ((151, 9, 10, "FL", "FR"), (171, 10, 10, "FL", "FR"), (191, 5, 5, "RL", "RR")):
        block = {ch.number: ch for ch in CHANNELS if ch.corner == left and first <= ch.number < first + span}
        assert block, first
        for number, ch in block.items():
            other = CHANNELS.lookup(number + offset)
            assert other.fmu_variable == ch.fmu_variable.replace(f"{left}.", f"{right}.", 1)
            assert other.unit == ch.unit and other.scale == ch.scale
    extra = {ch.number for ch in CHANNELS if ch.number > 119 and ch.corner in CORNERS}
    assert extra <= set(range(151, 170)) | set(range(171, 201))
    groups = {"body": range(121, 131), "table_pose": range(121, 131), "steering": range(131, 141)}
    for ch in CHANNELS:
        head = ch.fmu_variable.split(".", 1)[0]
        if head in groups:
            assert ch.number in groups[head], ch.name
        if head in ("solver", "setup"):
            assert 141 <= ch.number <= 150, ch.name


def test_lookup_by_number_name_rig_name_fmu_variable_and_case():
    ch = CHANNELS.lookup(4)
    assert (ch.name, ch.rig_name, ch.fmu_variable, ch.unit) == (
        "FL toe",
        "FrontLHwheeltoeindeg",
        "FL.toe",
        "deg",
    )
    assert CHANNELS.lookup("FL toe") is ch
    assert CHANNELS.lookup("FrontLHwheeltoeindeg") is ch
    assert CHANNELS.lookup("FL.toe") is ch
    assert CHANNELS.lookup("fl TOE") is ch
    assert CHANNELS.lookup("4") is ch
    assert CHANNELS.lookup(ch) is ch
    assert "FL toe" in CHANNELS and "nonsense" not in CHANNELS


def test_unknown_channel_lists_close_matches():
    with pytest.raises(ChannelError) as info:
        CHANNELS.lookup("FL too")
    assert any("FL toe" in m for m in info.value.close_matches)
    with pytest.raises(ChannelError) as info:
        CHANNELS.lookup(30)
    assert info.value.close_matches  # nearest numbers
    with pytest.raises(KeyError):
        CHANNELS.lookup(True)


def test_loading_rejects_duplicate_numbers_and_names():
    header = (
        "number,name,rig_name,unit,fmu_variable,scale,setup_variable,relative_to_setup,kind,description\n"
    )
    row1 = "1,A,RA,mm,x.a,1000,,no,continuous,\n"
    with pytest.raises(ValueError, match="number 1 used twice"):
        load_channel_table(header + row1 + "1,B,RB,mm,x.b,1000,,no,continuous,\n")
    with pytest.raises(ValueError, match="name 'A'"):
        load_channel_table(header + row1 + "2,A,RB,mm,x.b,1000,,no,continuous,\n")
    with pytest.raises(ValueError, match="kind"):
        load_channel_table(header + "1,A,RA,mm,x.a,1000,,no,sometimes,\n")


def test_parse_scale():
    assert parse_scale("1000") == 1000.0
    assert parse_scale("180/pi") == pytest.approx(180 / math.pi)
    assert parse_scale(" pi / 2 ") == pytest.approx(math.pi / 2)
    for bad in ("", "abc", "1/0", "0"):
        with pytest.raises((ValueError, ZeroDivisionError)):
            parse_scale(bad)


def test_channel_table_dataframe():
    frame = channel_table()
    assert list(frame.index) == [ch.number for ch in CHANNELS]
    assert frame.loc[4, "name"] == "FL toe"
    assert {"rig_name", "unit", "fmu_variable", "scale", "setup_variable", "description"} <= set(
        frame.columns
    )


def test_variables_csv_matches_the_generated_model_description(variables):
    """The FMU's modelDescription.xml is generated from fmu/variables.csv: names, types, VRs, ranges agree."""
    if not EMPTY_FMU.is_file():
        pytest.fail(f"{EMPTY_FMU} not built: run '.venv/bin/python fmu/build.py --variant empty'")
    from fmpy import read_model_description

    generated = catalog_from_model_description(read_model_description(str(EMPTY_FMU)))
    assert list(generated) == list(variables)
    for name, var in variables.items():
        other = generated[name]
        assert (other.type, other.causality, other.variability, other.value_reference) == (
            var.type,
            var.causality,
            var.variability,
            var.value_reference,
        ), name
        assert (other.unit or "") == var.unit, name
        assert other.min == var.min and other.max == var.max, name
        if var.start is not None and var.type != "String":
            assert other.start == var.start, name


# ---------------------------------------------------------------------------------------------- descriptions
def _cells(path: Path) -> dict[int, str]:
    """The description cells of channels.csv as written (blank ones too)."""
    import csv

    lines = [ln for ln in path.read_text(encoding="utf-8").splitlines() if ln.strip() and not ln.startswith("#")]
    return {int(row["number"]): row["description"] for row in csv.DictReader(lines)}


def test_no_channel_description_copies_its_variables(variables):
    """One source: a description cell in channels.csv is left blank when it would repeat the FMU
    variable's (with or without a corner prefix); the few that remain say something of their own."""
    cells = _cells(REPO / "kcengine" / "channels.csv")
    assert len(cells) == len(CHANNELS)
    for ch in CHANNELS:
        own = cells[ch.number]
        var = variables[ch.fmu_variable].description
        assert var, f"{ch.fmu_variable} has no description in fmu/variables.csv"
        assert ch.own_description == bool(own)
        if own:
            assert own not in (var, f"{ch.corner}: {var}"), ch.number
        else:
            assert ch.description == var, ch.number
    assert sum(bool(c) for c in cells.values()) <= 8  # the exceptions, not the rule


def test_blank_descriptions_come_from_the_variables_given():
    header = "number,name,rig_name,unit,fmu_variable,scale,setup_variable,relative_to_setup,kind,description\n"
    text = header + "1,A,RA,mm,x.a,1000,,no,continuous,\n2,B,RB,mm,x.b,1000,,no,continuous,its own\n"
    bare = load_channel_table(text)
    assert [ch.description for ch in bare] == ["", "its own"]
    described = bare.described_by({"x.a": Variable("x.a", "Real", "output", "continuous", 0, description="from A"),
                                    "x.b": Variable("x.b", "Real", "output", "continuous", 1, description="B's")})
    assert [ch.description for ch in described] == ["from A", "its own"]
    assert list(described) == list(bare)  # the same channels: descriptions are not identity


def test_a_rigs_channels_are_described_by_its_fmus_model_description():
    from kcengine import VirtualKCTestRig
    from tests.conftest import require_built

    with VirtualKCTestRig(require_built(EMPTY_FMU, ".venv/bin/python fmu/build.py --variant all")) as rig:
        catalog = rig.catalog
        assert catalog.source == str(EMPTY_FMU)
        for ch in rig.channels:
            expected = ch.description if ch.own_description else catalog[ch.fmu_variable].description
            assert expected and ch.description == expected
            assert ch == CHANNELS.lookup(ch.number)
