#!/usr/bin/env bash
# Benchmarks (set-up first): per-step cost against the empty-FMU floor and the real-time factor.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/bootstrap.sh
.venv/bin/python benchmarks/bench_fmu.py "$@"
.venv/bin/python benchmarks/bench_parallel.py --repeats 2
exec .venv/bin/python benchmarks/bench_suite.py
