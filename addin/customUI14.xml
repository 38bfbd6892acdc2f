<?xml version="1.0" encoding="UTF-8" standalone="yes"?>
<!-- The "K&C Rig" ribbon tab of the kcrig add-in (Office 2010+ custom UI, customUI14 part).
     Every button calls the one VBA callback KcOnAction (vba/KcRibbon.bas), which hands the button's
     id to kcengine.excel.entry.on_button; the ids are the keys of kcengine.excel.entry.BUTTONS. -->
<customUI xmlns="http://schemas.microsoft.com/office/2009/07/customui">
  <ribbon>
    <tabs>
      <tab id="kcTab" label="K&amp;C Rig" keytip="K">
        <group id="kcRunGroup" label="Run">
          <button id="kcRunSelected" label="Run selected rows" size="large" imageMso="MacroPlay"
                  onAction="KcOnAction" keytip="S"
                  screentip="Run selected rows"
                  supertip="Runs the tests of the selected rows of the Tests sheet and writes their channel sheets, metrics and charts into this workbook."/>
          <button id="kcRunAll" label="Run all" size="large" imageMso="RefreshAll"
                  onAction="KcOnAction" keytip="A"
                  screentip="Run all"
                  supertip="Runs every test of the Tests sheet (or those marked in its Run column) and writes the results into this workbook."/>
        </group>
        <group id="kcResultGroup" label="Results">
          <button id="kcOpenResult" label="Open result" size="large" imageMso="FileOpen"
                  onAction="KcOnAction" keytip="O"
                  screentip="Open result"
                  supertip="Goes to the channel sheet of the selected test row, or opens its result file."/>
          <button id="kcCompare" label="Compare with measurement" size="large" imageMso="ViewSideBySide"
                  onAction="KcOnAction" keytip="C"
                  screentip="Compare with measurement"
                  supertip="Compares the selected test's result with a measured K&amp;C result file."/>
          <button id="kcReport" label="Report" size="large" imageMso="FileSaveAsPdfOrXps"
                  onAction="KcOnAction" keytip="R"
                  screentip="Report"
                  supertip="Writes the PDF report of the tests run in this workbook."/>
        </group>
        <group id="kcStudyGroup" label="Design studies">
          <button id="kcDoe" label="DOE" size="large" imageMso="PivotTableInsert"
                  onAction="KcOnAction" keytip="D"
                  screentip="DOE"
                  supertip="Runs the design of experiments the DOE sheet defines and writes a row per variant (its parameters and K&amp;C metrics) into the DOE results sheet."/>
          <button id="kcTune" label="Tune" size="large" imageMso="GoalSeek"
                  onAction="KcOnAction" keytip="U"
                  screentip="Tune"
                  supertip="Fits the Tune sheet's parameters to its measurements and target metrics, writes the tuned vehicle file and the Tune results sheet; the base vehicle file stays as it is."/>
        </group>
        <group id="kcSetupGroup" label="Set-up">
          <button id="kcSettings" label="Settings" size="large" imageMso="PropertySheet"
                  onAction="KcOnAction" keytip="T"
                  screentip="Settings"
                  supertip="Shows the Settings sheet: the vehicle file and the FMU this workbook runs with."/>
        </group>
      </tab>
    </tabs>
  </ribbon>
</customUI>
