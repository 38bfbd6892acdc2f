"""The add-in's text sources in ``addin/``: the ribbon XML, the VBA modules, the xlwings config.

They are the source of truth of the add-in (``kcrig addin build`` turns them into the ``.xlam``); this
module reads and checks them, so that a broken source is an error naming the file, not an add-in
that Excel rejects without saying why.
"""

from __future__ import annotations

import csv
import re
from dataclasses import dataclass
from pathlib import Path

from lxml import etree

from ..errors import KcrigError

__all__ = ["ADDIN_DIR", "CUSTOMUI_NS", "PROJECT_NAME", "AddinSources", "fill_config", "read_sources", "vba_text"]

ADDIN_DIR = Path(__file__).resolve().parents[2] / "addin"
"""The checkout's ``addin/`` folder."""

PROJECT_NAME = "kcrig"
"""The add-in's name for xlwings: its config sheet ``kcrig.conf``, the user's ``~/.kcrig/kcrig.conf``
and the ``kcrig.conf`` beside a workbook (xlwings' ``PROJECT_NAME`` constant)."""

CUSTOMUI_NS = "http://schemas.microsoft.com/office/2009/07/customui"
"""The namespace of the Office 2010+ custom UI part (``customUI/customUI14.xml``)."""

_VB_NAME = re.compile(r'^Attribute VB_Name = "([^"]+)"\r?$', re.MULTILINE)
_PLACEHOLDER = re.compile(r"\{([a-z_]+)\}")


@dataclass(frozen=True)
class AddinSources:
    """The add-in's sources, read and checked.

    ``ribbon`` the customUI14 XML as bytes; ``modules`` module name -> VBA source (CRLF line ends, as
    the VBA project stores it), in file-name order; ``config`` the xlwings config entries (key,
    value template; ``{name}`` placeholders are filled at build time).
    """

    ribbon: bytes
    modules: dict[str, str]
    config: tuple[tuple[str, str], ...]


def vba_text(raw: bytes, where: str) -> str:
    """VBA source text from a ``.bas`` file's bytes: CRLF line ends, as the VBA project stores a module.

    The project's code page is Windows-1252; text it cannot hold is an error naming ``where``."""
    try:
        text = raw.decode("cp1252")
    except UnicodeDecodeError as exc:
        raise KcrigError(f"{where}: expected Windows-1252 text (the VBA project's code page), "
                         f"got byte 0x{raw[exc.start]:02x} at offset {exc.start}") from None
    return text.replace("\r\n", "\n").replace("\r", "\n").replace("\n", "\r\n")


def _read_modules(folder: Path) -> dict[str, str]:
    modules: dict[str, str] = {}
    paths = sorted(folder.glob("*.bas"))
    if not paths:
        raise KcrigError(f"{folder}: expected the add-in's VBA modules as .bas files, found none")
    for path in paths:
        text = vba_text(path.read_bytes(), str(path))
        match = _VB_NAME.match(text)
        if match is None:
            raise KcrigError(f'{path}: expected the first line \'Attribute VB_Name = "{path.stem}"\' '
                             f"(as the VBA editor exports a module), got {text.splitlines()[0]!r}"
                             if text else f"{path}: expected a VBA module, got an empty file")
        if match.group(1) != path.stem:
            raise KcrigError(f"{path}: expected VB_Name {path.stem!r} (the file's name), got {match.group(1)!r}")
        modules[path.stem] = text
    return modules


def _read_ribbon(path: Path) -> bytes:
    data = path.read_bytes()
    try:
        root = etree.fromstring(data)
    except etree.XMLSyntaxError as exc:
        raise KcrigError(f"{path}: expected well-formed XML, got: {exc}") from None
    if root.tag != f"{{{CUSTOMUI_NS}}}customUI":
        raise KcrigError(f"{path}: expected a customUI element in the namespace {CUSTOMUI_NS}, got {root.tag}")
    return data


def _read_config(path: Path) -> tuple[tuple[str, str], ...]:
    """The config in xlwings' own file format: one ``"KEY","value"`` line per entry."""
    entries = []
    with path.open(encoding="utf-8", newline="") as handle:
        for number, row in enumerate(csv.reader(handle), 1):
            if not row:
                continue
            if len(row) != 2 or not row[0]:
                raise KcrigError(f'{path}, line {number}: expected "KEY","value", got {",".join(row)!r}')
            key, value = row[0].upper(), row[1]
            if key == "LICENSE_KEY":
                raise KcrigError(f"{path}, line {number}: the add-in uses xlwings' BSD core only and must "
                                 "not carry a LICENSE_KEY")
            entries.append((key, value))
    return tuple(entries)


def read_sources(folder: Path = ADDIN_DIR) -> AddinSources:
    """The sources in ``folder`` (``customUI14.xml``, ``vba/*.bas``, ``kcrig.conf``), checked."""
    for name in ("customUI14.xml", "vba", f"{PROJECT_NAME}.conf"):
        if not (folder / name).exists():
            raise KcrigError(f"{folder / name}: the add-in's sources are missing (kcrig addin build runs "
                             "from a kcrig checkout, whose addin/ folder holds them)")
    return AddinSources(
        ribbon=_read_ribbon(folder / "customUI14.xml"),
        modules=_read_modules(folder / "vba"),
        config=_read_config(folder / f"{PROJECT_NAME}.conf"),
    )


def fill_config(config: tuple[tuple[str, str], ...], values: dict[str, str]) -> list[tuple[str, str]]:
    """The config entries with their ``{name}`` placeholders filled from ``values``; an entry whose
    value is empty after filling is left out, so that the user's own config files can still set it
    (xlwings takes the first layer that has a key: the add-in's sheet comes before the files)."""
    out = []
    for key, template in config:
        unknown = set(_PLACEHOLDER.findall(template)) - set(values)
        if unknown:
            raise KcrigError(f"{PROJECT_NAME}.conf, key {key}: unknown placeholder "
                             f"{{{sorted(unknown)[0]}}}; expected one of {', '.join(sorted(values))}")
        value = _PLACEHOLDER.sub(lambda m: values[m.group(1)], template)
        if value:
            out.append((key, value))
    return out
