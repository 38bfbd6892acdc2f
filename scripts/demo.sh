#!/usr/bin/env bash
# The main job: set up the machine (bootstrap), then run the example vehicle's tests on the
# virtual rig (set-up, bounce, roll), print the K&C summary and write the result files.
# Extra arguments go to `kcrig demo` (e.g. --out DIR).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/bootstrap.sh
exec .venv/bin/kcrig demo "$@"
