"""``kcrig addin install`` and ``kcrig addin build`` as a user runs them, and where the add-in goes."""

from __future__ import annotations

from pathlib import Path

import pytest
import xlwings

from kcengine.addin.install import install_addin, mac_script_folder, xlstart_folder
from kcengine.cli import main
from kcengine.errors import KcrigError
from tests.addin_readback import config_sheet, olevba_modules


def test_xlstart_on_windows(tmp_path):
    appdata = tmp_path / "AppData" / "Roaming"
    assert xlstart_folder("win32", {"APPDATA": str(appdata)}) is None  # Excel never ran: no folder
    assert xlstart_folder("win32", {}) is None
    (appdata / "Microsoft" / "Excel").mkdir(parents=True)
    assert xlstart_folder("win32", {"APPDATA": str(appdata)}) == appdata / "Microsoft" / "Excel" / "XLSTART"


@pytest.mark.parametrize("content", ["User Content.localized", "User Content"])
def test_xlstart_on_macos(tmp_path, content):
    assert xlstart_folder("darwin", home=tmp_path) is None
    group = tmp_path / "Library" / "Group Containers" / "UBF8T346G9.Office"
    (group / content).mkdir(parents=True)
    startup = "Startup.localized" if content.endswith(".localized") else "Startup"
    assert xlstart_folder("darwin", home=tmp_path) == group / content / startup / "Excel"


def test_no_xlstart_on_linux(tmp_path):
    assert xlstart_folder("linux", {"APPDATA": str(tmp_path)}, home=tmp_path) is None


def test_install_into_a_folder_copies_the_built_file(tmp_path):
    built = tmp_path / "kcrig.xlam"
    built.write_bytes(b"PK\x03\x04 stands for a built add-in")
    installed = install_addin(built, tmp_path / "XLSTART", platform="win32")
    assert installed.path == tmp_path / "XLSTART" / "kcrig.xlam"
    assert installed.path.read_bytes() == built.read_bytes()
    assert installed.script is None
    assert sorted(p.name for p in (tmp_path / "XLSTART").iterdir()) == ["kcrig.xlam"]  # no temporary file


def test_install_on_a_mac_also_enables_runpython(tmp_path):
    built = tmp_path / "kcrig.xlam"
    built.write_bytes(b"add-in")
    installed = install_addin(built, tmp_path / "Excel", platform="darwin", home=tmp_path)
    script = Path(xlwings.__file__).resolve().parent / f"xlwings-{xlwings.__version__}.applescript"
    assert installed.script == mac_script_folder(tmp_path) / script.name
    assert installed.script.read_bytes() == script.read_bytes()


def test_install_without_excel_says_where_it_goes(tmp_path):
    built = tmp_path / "kcrig.xlam"
    built.write_bytes(b"add-in")
    installed = install_addin(built, None, platform="linux", home=tmp_path)
    assert installed.path is None
    text = "\n".join(installed.messages)
    assert str(built) in text and "XLSTART" in text and "File > Options > Add-ins" in text


def test_install_needs_a_built_addin(tmp_path):
    with pytest.raises(KcrigError, match="kcrig addin build"):
        install_addin(tmp_path / "missing.xlam", tmp_path)


def test_cli_build_and_install(tmp_path, capsys):
    out = tmp_path / "out" / "kcrig.xlam"
    assert main(["addin", "build", "--out", str(out), "--interpreter", r"C:\Py\python.exe",
                 "--pythonpath", r"C:\kcrig"]) == 0
    printed = capsys.readouterr().out
    assert f"Built {out}" in printed and r"INTERPRETER_WIN = C:\Py\python.exe" in printed
    assert "KcRibbon" in olevba_modules(out)
    assert config_sheet(out)[1][:2] == [("INTERPRETER_WIN", r"C:\Py\python.exe"), ("PYTHONPATH", r"C:\kcrig")]
    assert main(["addin", "install", "--from", str(out), "--to", str(tmp_path / "XLSTART")]) == 0
    assert (tmp_path / "XLSTART" / "kcrig.xlam").read_bytes() == out.read_bytes()
    # Without --from the add-in is built afresh for the copy, with the options given.
    assert main(["addin", "install", "--to", str(tmp_path / "other"), "--pythonpath", r"D:\x"]) == 0
    assert ("PYTHONPATH", r"D:\x") in config_sheet(tmp_path / "other" / "kcrig.xlam")[1]


def test_cli_errors_are_one_line(tmp_path, capsys):
    assert main(["addin", "build", "--out", str(tmp_path / "kcrig.xlsm")]) == 1
    assert "kcrig addin: error: --out" in capsys.readouterr().err
    assert main(["addin", "build", "--out", str(tmp_path / "a.xlam"), "--interpreter", r"C:\a",
                 "--interpreter", r"D:\b"]) == 1
    assert "at most one Windows and one macOS path" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())
