#!/usr/bin/env bash
# The scale issue's single-solve targets against a baseline binary, alternated in each of ROUNDS
# rounds (default 3) so that both see the same machine state (docs/benchmarks.md "Scale"):
# `rabrl likelihood` at 1024^2 (target 3 s) and `rabrl learn --method maxent` at 512^2 (target
# 5 s) on bench/learn_512.sh's workloads, 2 threads, whole processes.
#   bench/single_solve_targets.sh [BUILD] [BASELINE_RABRL] [OUT]
# BASELINE_RABRL: another build's `rabrl` (e.g. one built from an earlier commit in a git
# worktree); without it only BUILD is timed.
set -euo pipefail
BUILD=${1:-build}
BASE=${2:-}
OUT=${3:-out/bench-single-solve-targets}
ROUNDS=${ROUNDS:-3}
HERE=$(dirname "$0")
# shellcheck source=bench/common.sh
. "$HERE/common.sh"
single_solve_workloads "$BUILD" "$OUT"
bins=("$BUILD/rabrl")
[ -n "$BASE" ] && bins=("$BASE" "$BUILD/rabrl")
echo "| round | workload | ${bins[*]} (ms) |"
echo "|---|---|---|"
for r in $(seq "$ROUNDS"); do
  row=()
  for b in "${bins[@]}"; do
    row+=("$(ms "$b" --threads 2 likelihood --map "$OUT/1024/map.yaml" --demos "$OUT/1024/demos.csv" \
      --weights grass=-1,mud=-2,asphalt=0.5)")
  done
  echo "| $r | likelihood 1024^2 | ${row[*]} |"
  row=()
  for i in "${!bins[@]}"; do
    row+=("$(ms "${bins[$i]}" --quiet --threads 2 learn --method maxent --map "$OUT/512/map.yaml" \
      --demos "$OUT/512/demos.csv" --out "$OUT/maxent-$i")")
  done
  echo "| $r | learn --method maxent 512^2 | ${row[*]} |"
done
