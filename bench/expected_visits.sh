#!/usr/bin/env bash
# The jobs whose time goes into expected visits (docs/benchmarks.md "Expected visits by
# activation number"), against a baseline binary, alternated in each of ROUNDS rounds (default
# 3) so that both see the same machine state, on bench/learn_512.sh's workloads:
#   `rabrl likelihood` at 1024^2 (5 flows at tau = 1) on 1 and on 2 threads,
#   `rabrl learn --likelihood paper --prior flat` at 512^2 (a flow per vector and drive),
#   `rabrl learn --method maxent` at 512^2 (5 flows per objective evaluation).
# With WORKLOAD=route, one route driven 8 times toward one goal instead (common.sh's
# route_workloads: the flows in lanes across drives, docs/benchmarks.md "Flows in lanes across
# drives"). Prints the wall milliseconds, then whether the two binaries wrote the same bytes
# (the likelihood's JSON, the posterior table, MaxEnt's weights), and where not, how far apart
# they are, relative.
#   bench/expected_visits.sh BUILD BASELINE_RABRL [OUT]
set -euo pipefail
BUILD=${1:?BUILD}
BASE=${2:?BASELINE_RABRL}
WORKLOAD=${WORKLOAD:-distinct}
OUT=${3:-out/bench-expected-visits-$WORKLOAD}
ROUNDS=${ROUNDS:-3}
HERE=$(dirname "$0")
# shellcheck source=bench/common.sh
. "$HERE/common.sh"
if [ "$WORKLOAD" = route ]; then
  route_workloads "$BUILD" "$OUT"
else
  single_solve_workloads "$BUILD" "$OUT"
fi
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
/usr/bin/python3 - "$OUT" <<'PY'
import csv, json, sys
out = sys.argv[1]
rel = lambda a, b: abs(a - b) / max(abs(a), abs(b), 1e-300)
a, b = (json.load(open(f"{out}/likelihood-{i}.json")) for i in (0, 1))
pairs = list(zip(a["demonstrations"], b["demonstrations"]))
mu = max(rel(x, y) for da, db in pairs
         for x, y in zip(da["expected_feature_counts"], db["expected_feature_counts"]))
ll = max(rel(da["log_likelihood"], db["log_likelihood"]) for da, db in pairs)
print(f"likelihood: expected counts within {mu:.1e}, log-likelihoods within {ll:.1e} relative")
a, b = (json.load(open(f"{out}/maxent-{i}/model.json")) for i in (0, 1))
print("maxent weights:", "the same" if a["weights"] == b["weights"] else
      "within %.1e relative" % max(rel(x, y) for x, y in zip(a["weights"], b["weights"])),
      a["weights"])
rows = [list(csv.reader(open(f"{out}/paper-{i}/posterior.csv"))) for i in (0, 1)]
worst = 0.0
for ra, rb in zip(rows[0][1:], rows[1][1:]):
    for x, y in zip(ra, rb):
        try:
            worst = max(worst, rel(float(x), float(y)))
        except ValueError:
            pass
print(f"paper posterior.csv within {worst:.1e} relative")
PY
