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
