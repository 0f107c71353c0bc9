#!/usr/bin/env bash
# The jobs whose time goes into expected visits (docs/benchmarks.md "Expected visits by
# activation number"), against a baseline binary, alternated in each of ROUNDS rounds (default
# 3) so that both see the same machine state, on bench/learn_512.sh's workloads:
#   `rabrl likelihood` at 1024^2 (5 flows at tau = 1) on 1 and on 2 threads,
#   `rabrl learn --likelihood paper --prior flat` at 512^2 (a flow per vector and drive),
#   `rabrl learn --method maxent` at 512^2 (5 flows per objective evaluation).
# Prints the wall milliseconds, then whether the two binaries wrote the same bytes (the
# likelihood's JSON, the posterior table, MaxEnt's weights).
#   bench/expected_visits.sh BUILD BASELINE_RABRL [OUT]
set -euo pipefail
BUILD=${1:?BUILD}
BASE=${2:?BASELINE_RABRL}
OUT=${3:-out/bench-expected-visits}
ROUNDS=${ROUNDS:-3}
HERE=$(dirname "$0")
# shellcheck source=bench/common.sh
. "$HERE/common.sh"
single_solve_workloads "$BUILD" "$OUT"
bins=("$BASE" "$BUILD/rabrl")
lik=(likelihood --map "$OUT/1024/map.yaml" --demos "$OUT/1024/demos.csv"
  --weights grass=-1,mud=-2,asphalt=0.5)
small=(--map "$OUT/512/map.yaml" --demos "$OUT/512/demos.csv")
echo "| round | workload | baseline (ms) | build (ms) |"
echo "|---|---|---|---|"
for r in $(seq "$ROUNDS"); do
  for threads in 1 2; do
    row=()
    for i in 0 1; do
      row+=("$(ms "${bins[$i]}" --threads "$threads" "${lik[@]}")")
    done
    echo "| $r | likelihood 1024^2, $threads thread(s) | ${row[0]} | ${row[1]} |"
  done
  row=()
  for i in 0 1; do
    row+=("$(ms "${bins[$i]}" --quiet --threads 2 learn --method rabrl --likelihood paper \
      --prior flat "${small[@]}" --out "$OUT/paper-$i")")
  done
  echo "| $r | learn --likelihood paper 512^2 | ${row[0]} | ${row[1]} |"
  row=()
  for i in 0 1; do
    row+=("$(ms "${bins[$i]}" --quiet --threads 2 learn --method maxent "${small[@]}" \
      --out "$OUT/maxent-$i")")
  done
  echo "| $r | learn --method maxent 512^2 | ${row[0]} | ${row[1]} |"
done
for i in 0 1; do "${bins[$i]}" --threads 2 "${lik[@]}" > "$OUT/likelihood-$i.json"; done
same() { cmp -s "$1" "$2" && echo "the same bytes" || echo "DIFFERENT"; }
echo "likelihood JSON: $(same "$OUT/likelihood-0.json" "$OUT/likelihood-1.json")"
echo "paper posterior.csv: $(same "$OUT/paper-0/posterior.csv" "$OUT/paper-1/posterior.csv")"
/usr/bin/python3 - "$OUT/maxent-0/model.json" "$OUT/maxent-1/model.json" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:])
print("maxent weights:", "the same" if a["weights"] == b["weights"] else "DIFFERENT",
      a["weights"])
PY
