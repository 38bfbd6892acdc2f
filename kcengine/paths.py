"""Checks on the places kcrig writes to, made before a run so that no run is lost at its end."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from .errors import KcrigError

__all__ = ["writable_folder"]


def writable_folder(path: Path, option: str = "--out") -> Path:
    """``path`` as a folder kcrig can write into, made if missing; checked by writing a probe file
    (permissions alone do not tell: ACLs, read-only mounts, root). :class:`KcrigError` naming
    ``option`` (the command-line option or setting that gave it) if not."""
    if path.exists() and not path.is_dir():
        raise KcrigError(f"{option} {path}: expected a folder, got a file")
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".kcrig-probe-", dir=path)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise KcrigError(f"{option} {path}: expected a folder kcrig can write into, got: "
                         f"{exc.strerror or exc}") from None
    return path
