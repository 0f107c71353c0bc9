#!/usr/bin/env bash
# `rabrl learn --method rabrl --prior flat` with the posterior's corridors (the default) and
# without (--corridor-stretch 0), alternated ROUNDS times in one script so that the ratio is on
# one machine state (docs/benchmarks.md, "Corridors").
#   bench/corridor_learn.sh [BUILD] [N...]
# Environment: ROUNDS (default 2). The workloads are bench/learn_512.sh's map and 5
# demonstrations at each side N (default 1024 2048), written under out/bench-corridor-N.
set -euo pipefail
HERE=$(dirname "$0")
# shellcheck source=bench/common.sh
. "$HERE/common.sh"
BUILD=${1:-build}
shift || true
SIZES=${*:-1024 2048}
for n in $SIZES; do
  dir=out/bench-corridor-$n
  [ -f "$dir/demos.csv" ] || N=$n DATA_ONLY=1 bench/learn_512.sh "$BUILD" "$dir"
  for round in $(seq "${ROUNDS:-2}"); do
    for stretch in 1.2 0; do
      timed_learn "$n^2 round $round --corridor-stretch $stretch" "$dir/time" "$BUILD/rabrl" \
        --map "$dir/map.yaml" --demos "$dir/demos.csv" --method rabrl --prior flat \
        --corridor-stretch "$stretch" --out "$dir/model-$stretch"
    done
  done
  /usr/bin/python3 - "$dir" <<'PY'
import csv, sys
d = sys.argv[1]
a = list(csv.reader(open(f"{d}/model-1.2/posterior.csv")))
b = list(csv.reader(open(f"{d}/model-0/posterior.csv")))
head = a[0]
worst = 0.0
for ra, rb in zip(a[1:], b[1:]):
    for k, name in enumerate(head):
        if name in ("log_likelihood", "log_posterior") and ra[k] and rb[k]:
            x, y = float(ra[k]), float(rb[k])
            if x != y:  # equal infinities count as equal
                worst = max(worst, abs(x - y))
print(f"largest |difference| of log likelihood / log posterior over the vectors: {worst:.3g}")
PY
done
