#!/usr/bin/env bash
# The scale issue's `learn` target (2048^2 in at most 60 s) against a baseline binary:
# `rabrl learn --method rabrl --prior flat` on bench/learn_512.sh's workload (5 demonstrations)
# at each side N, both binaries alternated ROUNDS times so that they see the same machine state
# (docs/benchmarks.md, "Scale"). Prints per run the seconds, peak memory, solves and sweeps,
# then per size the largest difference of a marginal between the two binaries' last runs.
#   bench/learn_targets.sh [BUILD] [BASELINE_RABRL] [N...]
# BASELINE_RABRL: another build's `rabrl` (e.g. one built from an earlier commit in a git
# worktree); "" times BUILD alone. Environment: ROUNDS (default 2). Workloads are written under
# out/bench-corridor-N (shared with bench/corridor_learn.sh).
set -euo pipefail
HERE=$(dirname "$0")
# shellcheck source=bench/common.sh
. "$HERE/common.sh"
BUILD=${1:-build}
BASE=${2:-}
shift 2 || shift $# || true
SIZES=${*:-512 1024 2048}
bins=("$BUILD/rabrl")
[ -n "$BASE" ] && bins=("$BASE" "$BUILD/rabrl")
for n in $SIZES; do
  dir=out/bench-corridor-$n
  [ -f "$dir/demos.csv" ] || N=$n DATA_ONLY=1 bench/learn_512.sh "$BUILD" "$dir"
  for round in $(seq "${ROUNDS:-2}"); do
    for i in "${!bins[@]}"; do
      timed_learn "$n^2 round $round ${bins[$i]}" "$dir/time-$i" "${bins[$i]}" \
        --map "$dir/map.yaml" --demos "$dir/demos.csv" --method rabrl --prior flat \
        --out "$dir/targets-$i"
    done
  done
  if [ ${#bins[@]} -eq 2 ]; then
    /usr/bin/python3 - "$dir" "$n" <<'PY'
import json, sys
d, n = sys.argv[1:]
a = json.load(open(f"{d}/targets-0/model.json"))
b = json.load(open(f"{d}/targets-1/model.json"))
worst = 0.0
for f in a["features"]:
    for x, y in zip(a["per_feature"][f]["marginal"], b["per_feature"][f]["marginal"]):
        worst = max(worst, abs(x - y))
print(f"{n}^2: largest marginal difference between the binaries {worst:.2e}; selected "
      f"{a['selected']} and {b['selected']}; tau median {a['tau']['median']:.4f} and "
      f"{b['tau']['median']:.4f}")
PY
  fi
done
