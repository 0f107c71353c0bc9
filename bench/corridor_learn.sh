#!/usr/bin/env bash
# `rabrl learn --method rabrl --prior flat` with the posterior's corridors (the default) and
# without (--corridor-stretch 0), alternated ROUNDS times in one script so that the ratio is on
# one machine state (docs/benchmarks.md, "Corridors").
#   bench/corridor_learn.sh [BUILD] [N...]
# Environment: ROUNDS (default 2). The workloads are bench/learn_512.sh's map and 5
# demonstrations at each side N (default 1024 2048), written under out/bench-corridor-N.
set -euo pipefail
BUILD=${1:-build}
shift || true
SIZES=${*:-1024 2048}
for n in $SIZES; do
  dir=out/bench-corridor-$n
  [ -f "$dir/demos.csv" ] || N=$n DATA_ONLY=1 bench/learn_512.sh "$BUILD" "$dir"
  for round in $(seq "${ROUNDS:-2}"); do
    for stretch in 1.2 0; do
      /usr/bin/time -f "%e %M" -o "$dir/time" "$BUILD/rabrl" --quiet --threads 2 learn \
        --map "$dir/map.yaml" --demos "$dir/demos.csv" --method rabrl --prior flat \
        --corridor-stretch "$stretch" --out "$dir/model-$stretch" > /dev/null
      read -r secs kb < "$dir/time"
      /usr/bin/python3 - "$dir/model-$stretch/model.json" "$n" "$round" "$stretch" "$secs" "$kb" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
n, rnd, stretch, secs, kb = sys.argv[2:]
print(f"{n}^2 round {rnd} --corridor-stretch {stretch}: {float(secs):.1f} s, peak "
      f"{int(kb) / 1024:.0f} MiB, {j['solves']} solves ({j['corridor_solves']} in corridors), "
      f"{j['sweeps']} sweeps ({j['map_sweeps']:.0f} of the whole map's worth)")
PY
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
