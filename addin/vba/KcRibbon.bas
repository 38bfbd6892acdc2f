Attribute VB_Name = "KcRibbon"
' The one callback of the "K&C Rig" ribbon tab: every button of customUI14.xml names KcOnAction.
' It hands the button's id to Python (kcengine.excel.entry.on_button) through xlwings' RunPython;
' every decision lives there. This module only keeps Excel usable around the call: one command at
' a time, the status bar given back, and a failure shown instead of a macro left half run.
Option Explicit

' True while a command runs. Excel keeps handling ribbon clicks while it waits for Python, so a
' second click would otherwise start a second run on the same book.
Private Busy As Boolean

Public Sub KcOnAction(control As IRibbonControl)
    If Busy Then
        MsgBox "The K&C Rig is still busy with the last command." & vbCrLf & _
               "Please wait until it has finished, then click again.", vbInformation, "K&C Rig"
        Exit Sub
    End If
    Busy = True
    On Error GoTo Failed
    Application.StatusBar = "K&C Rig: starting Python..."
    RunPython "import kcengine.excel.entry as e; e.on_button('" & control.Id & "')"
Done:
    #If Mac Then
        ' On a Mac RunPython returns once Python has started; Python gives the status bar back.
    #Else
        Application.StatusBar = False
    #End If
    Busy = False
    Exit Sub
Failed:
    Application.StatusBar = False
    MsgBox "The K&C Rig could not run " & control.Id & ":" & vbCrLf & Err.Description & vbCrLf & vbCrLf & _
           "Check the interpreter and PYTHONPATH on the kcrig.conf sheet of the add-in " & _
           "(kcrig addin build --interpreter ... --pythonpath ...).", vbExclamation, "K&C Rig"
    Resume Done
End Sub
