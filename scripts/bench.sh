#!/usr/bin/env bash
# Benchmarks (set-up first), every figure printed with its target and the ratio (>= 1 meets it):
#   bench_fmu.py   the model step against the empty FMU in the same C step loop; a 45 s test through rig.run
#   bench_io.py    start-up (kcrig --help), one test through the CLI, the engine's cost per run, writing
#                  each result format against the simulation, the FMU's extraction, a 1000 Hz test's memory
#   bench_suite.py the whole standard suite through the CLI (CSV, MAT, MDF4; tests side by side as by default),
#                  end to end, with the peak memory of the largest process and of all processes together
#   bench_parallel.py the suite serially (--jobs 1) against --jobs 2
#   bench_doe.py   a 1000-variant DOE of a bounce test: serial, the pool of 2 and a 2-worker Dask LocalCluster;
#                  the cost of a variant against one rig.run
#   bench_workbook.py the suite written back into the workbook (the CLI end to end) against the CSV run; the
#                  commit alone, one more test into a book of 20, the result formats, a loop picture
# Extra arguments (e.g. --repeats 3) go to each. Best of N throughout: the machine is shared and noisy.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/bootstrap.sh
.venv/bin/python benchmarks/bench_fmu.py "$@"
.venv/bin/python benchmarks/bench_io.py "$@"
.venv/bin/python benchmarks/bench_parallel.py --repeats 2
.venv/bin/python benchmarks/bench_doe.py
.venv/bin/python benchmarks/bench_workbook.py "$@"
exec .venv/bin/python benchmarks/bench_suite.py "$@"
