"""The ribbon callback's behaviour, run as VBA: the add-in's KcRibbon module (as olevba reads it from
the built .xlam) in pyOpenVBA's VBA interpreter, with Excel's object model it brings.

xlwings' RunPython needs Excel and Python's COM server, so a VBA stand-in takes its place here: it
records the command, and can fail as xlwings' call fails (a missing DLL raises a VBA error) or be
clicked again while it runs (Excel goes on handling ribbon clicks while it waits for Python). The
ribbon's IRibbonControl is a class with the one property the callback reads, Id.
"""

from __future__ import annotations

import ast
import xml.etree.ElementTree as ET
import zipfile

import pytest
from pyopenvba.apps.excel import ExcelApplication

from tests.addin_readback import CUI, olevba_modules

STAND_IN = """
Public Commands As String
Public Mode As String
Public StatusDuringRun As Variant
Public Control As IRibbonControl

Public Function RunPython(PythonCommand As String)
    Commands = Commands & PythonCommand & "|"
    StatusDuringRun = Application.StatusBar
    If Mode = "fail" Then Err.Raise 53, , "File not found: xlwings64-0.37.8.dll"
    If Mode = "click again" Then KcOnAction Control
End Function

Public Sub Click(Id As String, WhatHappens As String)
    Mode = WhatHappens
    Commands = ""
    Set Control = New IRibbonControl
    Control.Id = Id
    KcOnAction Control
End Sub
"""


@pytest.fixture(scope="module")
def shipped(tmp_path_factory) -> dict[str, str]:
    from kcengine.addin.build import build_addin

    out = tmp_path_factory.mktemp("addin") / "kcrig.xlam"
    build_addin(out, interpreters=[r"C:\Python\python.exe"], pythonpath="")
    with zipfile.ZipFile(out) as package:
        ribbon = ET.fromstring(package.read("customUI/customUI14.xml"))
    return {"KcRibbon": olevba_modules(out)["KcRibbon"],
            "ids": " ".join(b.get("id") for b in ribbon.iter(f"{CUI}button"))}


@pytest.fixture()
def excel(shipped) -> ExcelApplication:
    app = ExcelApplication()
    app.add_workbook()
    app.add_module(shipped["KcRibbon"], name="KcRibbon")
    app.add_module(STAND_IN, name="XlwingsStandIn")
    app.add_module("Public Id As String\n", name="IRibbonControl", kind="class")
    return app


def commands(app: ExcelApplication) -> list[str]:
    return [c for c in str(app.evaluate("Commands")).split("|") if c]


def test_each_button_runs_its_entry_point(excel, shipped):
    for control_id in shipped["ids"].split():
        excel.run("Click", control_id, "")
        (command,) = commands(excel)
        # The command RunPython hands to Python: import the entry module, call on_button(id).
        tree = ast.parse(command)
        assert [ast.unparse(node) for node in tree.body] == [
            "import kcengine.excel.entry as e", f"e.on_button({control_id!r})"]
        assert excel.evaluate("StatusDuringRun") == "K&C Rig: starting Python..."
        assert excel.evaluate("Application.StatusBar") is False  # Excel's own status bar given back
    assert excel.dialogs == []


def test_the_command_calls_the_real_entry_point(excel, monkeypatch):
    from kcengine.excel import entry

    excel.run("Click", "kcReport", "")
    (command,) = commands(excel)
    called = []
    monkeypatch.setattr(entry, "on_button", called.append)  # the command run as Python runs it; no Excel here
    exec(compile(command, "<RunPython>", "exec"), {})
    assert called == ["kcReport"]


def test_second_click_during_a_run_is_refused_politely(excel):
    excel.run("Click", "kcRunAll", "click again")
    assert len(commands(excel)) == 1  # the second click started nothing
    ((kind, prompt, title, style),) = excel.dialogs
    assert (kind, title, style) == ("MsgBox", "K&C Rig", 64)  # vbInformation
    assert "still busy" in prompt
    excel.run("Click", "kcRunAll", "")  # once the run is over, a click runs again
    assert len(commands(excel)) == 1 and len(excel.dialogs) == 1


def test_a_failing_call_is_shown_and_excel_stays_usable(excel):
    excel.run("Click", "kcRunSelected", "fail")
    ((kind, prompt, title, style),) = excel.dialogs
    assert (kind, title, style) == ("MsgBox", "K&C Rig", 48)  # vbExclamation
    assert "kcRunSelected" in prompt and "File not found: xlwings64-0.37.8.dll" in prompt
    assert "kcrig.conf" in prompt  # where to look
    assert excel.evaluate("Application.StatusBar") is False
    excel.run("Click", "kcRunSelected", "")  # not left busy: the next click runs
    assert len(commands(excel)) == 1 and len(excel.dialogs) == 1
