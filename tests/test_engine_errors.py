"""kcengine.errors: fields, messages, builtin bases and pickling."""

import pickle

import pytest

from kcengine.errors import (
    ChannelError,
    FmuError,
    KcrigError,
    ScheduleError,
    VehicleFileError,
)

EXAMPLES = [
    VehicleFileError("car.json", "mass.total_kg", "a number in [100, 10000] kg", "50"),
    VehicleFileError(
        "car.json", "front.spring", "x", "y", text="unknown key 'front.sprng' (did you mean 'front.spring'?)"
    ),
    VehicleFileError(
        "car.json", None, "valid JSON", "Expecting value", text="JSON syntax error at line 1, column 1"
    ),
    FmuError("fmi2DoStep", 3, 1.25, ["[Error] logStatusError: no convergence"], "step 3 of 10"),
    FmuError("open FMU", detail="file missing"),
    ScheduleError("table_z", "values within [-0.3, 0.3] m", "0.5 m at t = 1 s"),
    ChannelError("FL too", ["'FL toe' (4)"]),
    KcrigError("plain"),
]


@pytest.mark.parametrize("error", EXAMPLES, ids=lambda e: type(e).__name__)
def test_pickle_round_trip_keeps_type_fields_and_message(error):
    copy = pickle.loads(pickle.dumps(error))
    assert type(copy) is type(error)
    assert str(copy) == str(error)
    for name in type(error)._fields:
        assert getattr(copy, name) == getattr(error, name)


def test_builtin_bases():
    assert isinstance(EXAMPLES[0], ValueError) and isinstance(EXAMPLES[0], KcrigError)
    assert isinstance(EXAMPLES[3], RuntimeError) and isinstance(EXAMPLES[3], KcrigError)
    assert isinstance(EXAMPLES[5], ValueError) and isinstance(EXAMPLES[5], KcrigError)
    assert isinstance(EXAMPLES[6], KeyError) and isinstance(EXAMPLES[6], KcrigError)


def test_vehicle_file_error_message_names_file_key_expected_got():
    error = EXAMPLES[0]
    assert (
        str(error)
        == "vehicle file 'car.json': key 'mass.total_kg': expected a number in [100, 10000] kg, got 50"
    )
    assert (error.path, error.key, error.expected, error.got) == (
        "car.json",
        "mass.total_kg",
        "a number in [100, 10000] kg",
        "50",
    )
    assert str(EXAMPLES[1]).startswith("vehicle file 'car.json': unknown key 'front.sprng'")


def test_fmu_error_message_has_function_status_time_and_log():
    error = EXAMPLES[3]
    text = str(error)
    assert text.startswith("fmi2DoStep failed with status fmi2Error at t = 1.25 s: step 3 of 10")
    assert "FMU log:\n  [Error] logStatusError: no convergence" in text
    assert error.status_name == "fmi2Error"
    assert error.messages == ("[Error] logStatusError: no convergence",)
    assert str(EXAMPLES[4]) == "open FMU failed: file missing"


def test_schedule_and_channel_error_messages():
    assert (
        str(EXAMPLES[5]) == "schedule 'table_z': expected values within [-0.3, 0.3] m, got 0.5 m at t = 1 s"
    )
    text = str(EXAMPLES[6])
    assert text == "unknown channel 'FL too'; close matches: 'FL toe' (4)"
    assert not text.startswith('"')  # KeyError would quote the whole message
