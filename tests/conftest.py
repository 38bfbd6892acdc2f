"""Shared test helpers."""

from __future__ import annotations

from pathlib import Path

import pytest


def require_built(path: Path, how: str) -> Path:
    """The built artefact at path; a clear failure (never a skip) when the suite runs without it."""
    if not path.is_file():
        pytest.fail(f"{path} is missing: build it with '{how}'")
    return path


FMU_PATH = Path(__file__).resolve().parents[1] / "fmu" / "build" / "VirtualKCRig.fmu"


@pytest.fixture(scope="module")
def rig():
    """A VirtualKCTestRig on the built FMU, one per test module (a module may define its own)."""
    from kcengine import VirtualKCTestRig

    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py")) as r:
        yield r


_EXIT_STATUS: list[int] = []


def pytest_sessionfinish(session, exitstatus):  # noqa: ANN001, ANN201 -- pytest's hook signature
    _EXIT_STATUS.append(int(exitstatus))


def pytest_unconfigure(config):  # noqa: ANN001, ANN201
    import os
    import sys

    """Leave with pytest's status once everything is reported. A process-pool executor leaked by a test
    whose worker ended half-way through sending a result (seen twice at the end of a full run: its
    manager thread waits for the rest) would otherwise hang the interpreter's exit for good; the
    results are all in by now."""
    if _EXIT_STATUS and os.environ.get("KCRIG_TEST_HARD_EXIT", "1") == "1":
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(_EXIT_STATUS[-1])
