#!/usr/bin/env bash
# Drives that share a goal (docs/benchmarks.md "Flows in lanes across drives"): one route driven
# DRIVES times (default 8), from starts within 6 cells of each other to one goal, on
# bench/learn_512.sh's terrain, against a baseline binary, alternated in each of ROUNDS rounds
# (default 3):
#   `rabrl likelihood` at 1024^2 on 2 threads,
#   `rabrl learn --method maxent` at 512^2,
#   `rabrl learn --likelihood paper --prior flat` at 512^2.
# Prints the wall milliseconds, then how far the build's results are from the baseline's (the
# expected counts and log-likelihoods, MaxEnt's weights, the posterior table), relative.
#   bench/shared_goal_flows.sh BUILD BASELINE_RABRL [OUT]
set -euo pipefail
BUILD=${1:?BUILD}
BASE=${2:?BASELINE_RABRL}
OUT=${3:-out/bench-shared-goal}
ROUNDS=${ROUNDS:-3}
DRIVES=${DRIVES:-8}
HERE=$(dirname "$0")
# shellcheck source=bench/common.sh
. "$HERE/common.sh"
for n in 1024 512; do
  N=$n DATA_ONLY=1 "$HERE/learn_512.sh" "$BUILD" "$OUT/$n"
  # The route: a start and a goal at least n/2 apart, and DRIVES starts near the first.
  /usr/bin/python3 - "$OUT/$n" "$n" "$DRIVES" <<'PY'
import random, sys, zlib, struct
out, n, drives = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
raw = open(f"{out}/map.png", "rb").read()
# map.png is written by learn_512.sh: one IDAT chunk, filter 0 rows of RGB.
i = raw.index(b"IDAT")
length = struct.unpack(">I", raw[i - 4:i])[0]
pix = zlib.decompress(raw[i + 4:i + 4 + length])
free = lambda c, r: pix[r * (3 * n + 1) + 1 + 3 * c:r * (3 * n + 1) + 4 + 3 * c] != b"\x00\x00\x00"
rng = random.Random(7)
while True:
    c0, r0, c1, r1 = (rng.randrange(n) for _ in range(4))
    if free(c0, r0) and free(c1, r1) and max(abs(c0 - c1), abs(r0 - r1)) >= n // 2:
        break
starts = [(c0, r0)]
while len(starts) < drives:
    c, r = c0 + rng.randint(-6, 6), r0 + rng.randint(-6, 6)
    if 0 <= c < n and 0 <= r < n and free(c, r) and (c, r) not in starts:
        starts.append((c, r))
w = lambda c, r: f"{c + 0.5},{n - 1 - r + 0.5}"
with open(f"{out}/pairs.txt", "w") as f:
    for c, r in starts:
        f.write(f"{w(c, r)} {w(c1, r1)}\n")
PY
  echo "demo,x,y" > "$OUT/$n/demos.csv"
  k=0
  while read -r start goal; do
    "$BUILD/rabrl" --quiet plan --map "$OUT/$n/map.yaml" --weights grass=-1,mud=-2,asphalt=0.5 \
      --start "$start" --goal "$goal" --out "$OUT/$n/plan$k.csv" > /dev/null
    tail -n +2 "$OUT/$n/plan$k.csv" | awk -F, -v d="d$k" '{print d "," $5 "," $6}' \
      >> "$OUT/$n/demos.csv"
    k=$((k + 1))
  done < "$OUT/$n/pairs.txt"
done
bins=("$BASE" "$BUILD/rabrl")
lik=(likelihood --map "$OUT/1024/map.yaml" --demos "$OUT/1024/demos.csv"
  --weights grass=-1,mud=-2,asphalt=0.5)
small=(--map "$OUT/512/map.yaml" --demos "$OUT/512/demos.csv")
echo "| round | workload | baseline (ms) | build (ms) |"
echo "|---|---|---|---|"
for r in $(seq "$ROUNDS"); do
  row=()
  for i in 0 1; do row+=("$(ms "${bins[$i]}" --threads 2 "${lik[@]}")"); done
  echo "| $r | likelihood 1024^2 | ${row[0]} | ${row[1]} |"
  row=()
  for i in 0 1; do
    row+=("$(ms "${bins[$i]}" --quiet --threads 2 learn --method maxent "${small[@]}" \
      --out "$OUT/maxent-$i")")
  done
  echo "| $r | learn --method maxent 512^2 | ${row[0]} | ${row[1]} |"
  row=()
  for i in 0 1; do
    row+=("$(ms "${bins[$i]}" --quiet --threads 2 learn --method rabrl --likelihood paper \
      --prior flat "${small[@]}" --out "$OUT/paper-$i")")
  done
  echo "| $r | learn --likelihood paper 512^2 | ${row[0]} | ${row[1]} |"
done
for i in 0 1; do "${bins[$i]}" --threads 2 "${lik[@]}" > "$OUT/likelihood-$i.json"; done
/usr/bin/python3 - "$OUT" <<'PY'
import csv, json, sys
out = sys.argv[1]
rel = lambda a, b: abs(a - b) / max(abs(a), abs(b), 1e-300)
a, b = (json.load(open(f"{out}/likelihood-{i}.json")) for i in (0, 1))
mu = max(rel(x, y) for da, db in zip(a["demonstrations"], b["demonstrations"])
         for x, y in zip(da["expected_feature_counts"], db["expected_feature_counts"]))
ll = max(rel(da["log_likelihood"], db["log_likelihood"])
         for da, db in zip(a["demonstrations"], b["demonstrations"]))
print(f"likelihood: expected counts within {mu:.1e}, log-likelihoods within {ll:.1e} relative")
a, b = (json.load(open(f"{out}/maxent-{i}/model.json")) for i in (0, 1))
print("maxent weights within %.1e relative" % max(rel(x, y) for x, y in zip(a["weights"], b["weights"])),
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
