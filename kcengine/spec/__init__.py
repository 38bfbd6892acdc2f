"""Stage 1, test specifications: the workbook layout (:mod:`.layout`), a row as a validated, frozen
:class:`KCTest` (:mod:`.kctest`) and the reading of a workbook's rows (:mod:`.workbook`)."""

from .kctest import KCTest, SetupValues
from .layout import (
    AMPLITUDE_CODES,
    CODES_SHEET,
    COLUMNS,
    COLUMNS_SHEET,
    CORNERS,
    EXCITATIONS,
    FIRST_ROW,
    HEADER_ROW,
    RUN_COLUMNS,
    SOURCE_DIR,
    TESTS_SHEET,
    AmplitudeCode,
    Column,
    Excitation,
    RunColumn,
    TestSpecError,
    default_workbook,
    tests_pages_wide,
)
from .workbook import CreateKCTest, create_tests, list_tests, read_source_tests, read_tests

__all__ = [
    "AMPLITUDE_CODES",
    "CODES_SHEET",
    "COLUMNS",
    "COLUMNS_SHEET",
    "CORNERS",
    "EXCITATIONS",
    "FIRST_ROW",
    "HEADER_ROW",
    "RUN_COLUMNS",
    "tests_pages_wide",
    "SOURCE_DIR",
    "TESTS_SHEET",
    "AmplitudeCode",
    "Column",
    "CreateKCTest",
    "Excitation",
    "KCTest",
    "RunColumn",
    "SetupValues",
    "TestSpecError",
    "create_tests",
    "default_workbook",
    "list_tests",
    "read_source_tests",
    "read_tests",
]
