"""Shared test helpers."""

from __future__ import annotations

from pathlib import Path

import pytest


def require_built(path: Path, how: str) -> Path:
    """The built artefact at path; a clear failure (never a skip) when the suite runs without it."""
    if not path.is_file():
        pytest.fail(f"{path} is missing: build it with '{how}'")
    return path
