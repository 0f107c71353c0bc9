#!/usr/bin/env bash
# The posterior's sweep orders (docs/scale.md "Sweep order", docs/benchmarks.md "Soft orders"):
# `rabrl learn --method rabrl --prior flat` on bench/learn_512.sh's workload (5 demonstrations)
# at each side N, in `learn`'s default cost orders and in soft orders with MAX_ORDERS orders per
# goal and batch (default "3 8"), alternated in each of ROUNDS rounds (default 1). Prints per run
# the seconds, peak memory, solves and sweeps per solve (bench/common.sh timed_learn).
#   bench/soft_orders_learn.sh [BUILD] [N...]
# Workloads are written under out/bench-corridor-N (shared with bench/corridor_learn.sh).
set -euo pipefail
HERE=$(dirname "$0")
# shellcheck source=bench/common.sh
. "$HERE/common.sh"
BUILD=${1:-build}
shift || true
SIZES=${*:-512 1024 2048}
for n in $SIZES; do
  dir=out/bench-corridor-$n
  [ -f "$dir/demos.csv" ] || N=$n DATA_ONLY=1 bench/learn_512.sh "$BUILD" "$dir"
  for round in $(seq "${ROUNDS:-1}"); do
    timed_learn "$n^2 round $round cost (default)" "$dir/time-soft" "$BUILD/rabrl" \
      --map "$dir/map.yaml" --demos "$dir/demos.csv" --method rabrl --prior flat \
      --out "$dir/orders-cost"
    for k in ${MAX_ORDERS:-3 8}; do
      timed_learn "$n^2 round $round soft, $k orders" "$dir/time-soft" "$BUILD/rabrl" \
        --map "$dir/map.yaml" --demos "$dir/demos.csv" --method rabrl --prior flat \
        --sweep-order soft --max-orders "$k" --out "$dir/orders-soft-$k"
    done
  done
done
