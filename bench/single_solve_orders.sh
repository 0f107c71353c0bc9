#!/usr/bin/env bash
# Single solves in the goal's geometric order, the weights' own cost order and their soft
# cost-to-go order (`--sweep-order`; docs/scale.md, docs/benchmarks.md "Scale"): `rabrl
# likelihood` at 1024^2 and `rabrl learn --method maxent` at 512^2 on bench/learn_512.sh's
# workloads, 2 threads, the orders alternated in each of ROUNDS rounds (default 2), so that all
# see the same machine state. ORDERS (default "geometric cost soft"): the orders to time.
#   bench/single_solve_orders.sh [BUILD] [OUT]
set -euo pipefail
BUILD=${1:-build}
OUT=${2:-out/bench-single-solve-orders}
ROUNDS=${ROUNDS:-2}
HERE=$(dirname "$0")
# shellcheck source=bench/common.sh
. "$HERE/common.sh"
single_solve_workloads "$BUILD" "$OUT"
read -r -a orders <<< "${ORDERS:-geometric cost soft}"
echo "| round | workload | ${orders[*]} (ms) |"
echo "|---|---|---|"
for r in $(seq "$ROUNDS"); do
  row=()
  for o in "${orders[@]}"; do
    row+=("$(ms "$BUILD/rabrl" --threads 2 likelihood --sweep-order "$o" --map "$OUT/1024/map.yaml" \
      --demos "$OUT/1024/demos.csv" --weights grass=-1,mud=-2,asphalt=0.5)")
  done
  echo "| $r | likelihood 1024^2 | ${row[*]} |"
  row=()
  for o in "${orders[@]}"; do
    row+=("$(ms "$BUILD/rabrl" --quiet --threads 2 learn --method maxent --sweep-order "$o" \
      --map "$OUT/512/map.yaml" --demos "$OUT/512/demos.csv" --out "$OUT/maxent-$o")")
  done
  echo "| $r | learn --method maxent 512^2 | ${row[*]} |"
done
