"""Checks on the places kcrig writes to, made before a run so that no run is lost at its end, and the
checksum that names a file kcrig read (an FMU, a measurement)."""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

from .errors import KcrigError

__all__ = ["file_sha256", "writable_folder"]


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


def file_sha256(path: Path) -> str:
    """The SHA-256 of a file's bytes, as hex (read in 1 MiB blocks: any size in little memory)."""
    digest = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()
