#!/usr/bin/env bash
# `make bench`: every benchmark behind docs/benchmarks.md (takes about fifteen minutes on 2 cores).
set -euo pipefail
BUILD=${1:-build}
"$BUILD/bench/bench_planner"
"$BUILD/bench/bench_solver"
/usr/bin/python3 bench/reference/compare.py "$BUILD" 128 256 512
/usr/bin/python3 bench/reference/relaxation_maps.py "$BUILD"
bench/learn_512.sh "$BUILD"
/usr/bin/python3 bench/python_vs_cli.py "$BUILD"
bench/many_classes.sh "$BUILD"
"$BUILD/bench/sweep_order_bench" 2 512 1024
"$BUILD/rabrl" reproduce --out out/bench-reproduce --quiet | sed -n '/## Timings/,$p'
