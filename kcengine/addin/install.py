"""``kcrig addin install``: the built add-in into Excel's start-up folder (XLSTART).

Excel opens every workbook and add-in in the user's XLSTART folder when it starts, and trusts that
folder's macros: the add-in's tab is there at the next start, nothing to enable. Windows keeps it in
``%APPDATA%\\Microsoft\\Excel\\XLSTART``; Excel 2016+ for Mac in its Office group container. On a
Mac, RunPython also needs xlwings' AppleScript in Excel's script folder (what ``xlwings runpython
install`` copies), so it is copied too. Where there is no Excel (Linux, CI) nothing is copied: the
command says where the file goes and how to enable it.
"""

from __future__ import annotations

import os
import shutil
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from ..errors import KcrigError

__all__ = ["ENABLE_BY_HAND", "Installed", "install_addin", "mac_script_folder", "xlstart_folder"]

ENABLE_BY_HAND = (
    "To use it in Excel: copy it to Excel's XLSTART folder (Windows: %APPDATA%\\Microsoft\\Excel\\XLSTART; "
    "macOS: ~/Library/Group Containers/UBF8T346G9.Office/User Content/Startup/Excel), or in Excel choose "
    "File > Options > Add-ins, Manage: Excel Add-ins, Go..., Browse... and select the file (on a Mac: "
    "Tools > Excel Add-ins..., Browse...). Then restart Excel: the ribbon shows the tab 'K&C Rig'."
)
"""How to enable the add-in by hand (printed where there is no XLSTART folder)."""

_MAC_GROUP = Path("Library") / "Group Containers" / "UBF8T346G9.Office"


def xlstart_folder(platform: str = sys.platform, environ: Mapping[str, str] = os.environ,
                   home: Path | None = None) -> Path | None:
    """The user's XLSTART folder, or None where this system has none (no Excel installed).

    Windows: ``%APPDATA%\\Microsoft\\Excel\\XLSTART`` (made when ``%APPDATA%\\Microsoft\\Excel``
    exists, i.e. Excel has run); macOS: the ``Startup/Excel`` folder of the Office group container
    (``User Content.localized`` on newer Excel, ``User Content`` on older)."""
    home = Path.home() if home is None else home
    if platform == "win32":
        appdata = environ.get("APPDATA")
        if not appdata:
            return None
        excel = Path(appdata) / "Microsoft" / "Excel"
        return excel / "XLSTART" if excel.is_dir() else None
    if platform == "darwin":
        group = home / _MAC_GROUP
        for content, startup in (("User Content.localized", "Startup.localized"), ("User Content", "Startup")):
            if (group / content).is_dir():
                return group / content / startup / "Excel"
        return None
    return None


def mac_script_folder(home: Path | None = None) -> Path:
    """Where Excel for Mac looks for the AppleScript that RunPython calls."""
    return (Path.home() if home is None else home) / "Library" / "Application Scripts" / "com.microsoft.Excel"


@dataclass(frozen=True)
class Installed:
    """What ``install_addin`` did: the add-in's new path (None when not copied), the AppleScript
    copied on a Mac (None otherwise) and the lines to tell the user."""

    path: Path | None
    script: Path | None
    messages: tuple[str, ...]


def _copy(source: Path, folder: Path) -> Path:
    """``source`` into ``folder``, whole or not at all; a clear error when Excel holds the old copy."""
    from ..results.formats.common import atomic_path

    target = folder / source.name
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with atomic_path(target, suffix=source.suffix) as tmp:
            shutil.copyfile(source, tmp)
    except PermissionError as exc:
        raise KcrigError(f"{target}: cannot be replaced ({exc.strerror}); if Excel is running, close it "
                         "(it holds the add-in open) and install again") from None
    return target


def install_addin(addin: Path, folder: Path | None = None, *, platform: str = sys.platform,
                  home: Path | None = None) -> Installed:
    """Copy the built ``addin`` into ``folder`` (default: :func:`xlstart_folder`). Without a folder
    (no Excel here) nothing is copied and the messages say where it goes and how to enable it."""
    if not addin.is_file():
        raise KcrigError(f"{addin}: no built add-in there; build it first with 'kcrig addin build'")
    target_folder = folder if folder is not None else xlstart_folder(platform, home=home)
    if target_folder is None:
        return Installed(None, None, (
            f"No Excel start-up folder (XLSTART) on this system ({platform}); the add-in is {addin}.",
            ENABLE_BY_HAND))
    target = _copy(addin, target_folder)
    messages = [f"Installed {target}", "Restart Excel: the ribbon shows the tab 'K&C Rig'."]
    script = None
    if platform == "darwin":
        import xlwings

        from .build import XLWINGS_VERSION

        source = Path(xlwings.__file__).resolve().parent / f"xlwings-{XLWINGS_VERSION}.applescript"
        script = _copy(source, mac_script_folder(home))
        messages.insert(1, f"Installed {script} (RunPython calls it, as 'xlwings runpython install' does)")
    return Installed(target, script, tuple(messages))
