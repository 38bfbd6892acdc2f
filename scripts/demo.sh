#!/usr/bin/env bash
# The main job: set up the machine (bootstrap), then run the example workbook's standard test sequence
# (every row of its Tests sheet) on the virtual rig and write the results back into a copy of the
# workbook, out/KC_TestSpec_results.xlsx: a channel sheet and a charts sheet per test, the K&C Summary
# and Metrics sheets, each row's status, the Log; the result files beside it; then the printed PDF
# report, out/KC_TestSpec_results report.pdf (the car on the rig, the metrics table, a page of standard
# plots per test). The K&C summary is printed. The example workbook itself is left as it is. Extra
# arguments go to `kcrig run` (e.g. --tests 4.1 5.1, or --jobs 1).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/bootstrap.sh
mkdir -p out
exec .venv/bin/kcrig run workbooks/KC_TestSpec.xlsx --write-back --into out/KC_TestSpec_results.xlsx --summary --report "$@"
