#!/usr/bin/env bash
# `rabrl learn` with many declared terrain classes, few of them in the training area
# (docs/benchmarks.md, "Many classes").
#   bench/many_classes.sh [BUILD] [OUT]
# Environment: PRESENT (terrain classes in the image, 4 or up to 8; default 4), TOTALS (declared
# legend sizes, default "5 13 24"), PRIORS (default "uniform dirichlet"), RUNS (default 3),
# RANKS (default "1": one process, 2 threads; "1 2": then `mpirun -n 2`, 1 thread per rank;
# docs/scale.md, "Sharding").
# One 256 x 256 label map (8 x 8-cell blocks of grass, asphalt, gravel and dirt, 20% single-cell
# buildings, seeded) and 5 demonstrations (`rabrl plan` paths between seeded random free cells
# under grass -1, asphalt 0.5, gravel -0.5, dirt -1.5, ...), with the same image declared through a
# RUGD-style legend of 5, 13 and 24 classes (building an obstacle; 4, 12 and 23 features, 4 of
# them seen, the rest summed out exactly), under the uniform and the Dirichlet prior. Timed: the
# whole `rabrl learn` process, 2 threads, best of 3.
set -euo pipefail
BUILD=${1:-build}
OUT=${2:-out/bench-many-classes}
mkdir -p "$OUT"
PRESENT=${PRESENT:-4}
TOTALS=${TOTALS:-"5 13 24"}
PRIORS=${PRIORS:-"uniform dirichlet"}
RUNS=${RUNS:-3}
/usr/bin/python3 - "$OUT" "$PRESENT" <<'EOF'
import os, random, struct, sys, zlib
out = sys.argv[1]
n, bs = 256, 8
rng = random.Random(7)
# The 24 RUGD classes (id name R G B), in the dataset's order.
rugd = [("dirt", 108, 64, 20), ("sand", 255, 229, 204), ("grass", 0, 102, 0),
        ("tree", 0, 255, 0), ("pole", 0, 153, 153), ("water", 0, 128, 255),
        ("sky", 0, 0, 255), ("vehicle", 255, 255, 0), ("container", 255, 0, 127),
        ("asphalt", 64, 64, 64), ("gravel", 255, 128, 0), ("building", 255, 0, 0),
        ("mulch", 153, 76, 0), ("rock-bed", 102, 102, 0), ("log", 102, 0, 0),
        ("bicycle", 0, 255, 128), ("person", 204, 153, 255), ("fence", 102, 0, 204),
        ("bush", 255, 153, 204), ("sign", 0, 102, 102), ("rock", 153, 204, 255),
        ("bridge", 102, 255, 255), ("concrete", 101, 101, 11), ("picnic-table", 114, 85, 47)]
col = {name: (r, g, b) for name, r, g, b in rugd}
present = ["grass", "asphalt", "gravel", "dirt", "sand", "mulch", "concrete", "rock-bed"]
present = present[:int(sys.argv[2])]
block = [[rng.randrange(len(present)) for _ in range(n // bs + 1)] for _ in range(n // bs + 1)]
labels = [["building" if rng.random() < 0.2 else present[block[r // bs][c // bs]] for c in range(n)]
          for r in range(n)]
raw = b''.join(b'\x00' + bytes(v for c in range(n) for v in col[labels[r][c]]) for r in range(n))
def chunk(t, d):
    return struct.pack('>I', len(d)) + t + d + struct.pack('>I', zlib.crc32(t + d) & 0xffffffff)
png = b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', n, n, 8, 2, 0, 0, 0))
png += chunk(b'IDAT', zlib.compress(raw, 6)) + chunk(b'IEND', b'')
open(os.path.join(out, 'map.png'), 'wb').write(png)
# Legends of 5, 13 and 24 classes: the present ones and building first, then RUGD's order.
rest = [c for c in rugd if c[0] not in present + ["building"]]
for total in (len(present) + 1, 13, 24):
    classes = [c for c in rugd if c[0] in present + ["building"]] + rest[:total - len(present) - 1]
    with open(os.path.join(out, f'legend{total}.txt'), 'w') as f:
        f.write("# id name R G B\n")
        for i, (name, r, g, b) in enumerate(classes):
            f.write(f"{i + 1} {name} {r} {g} {b}\n")
    open(os.path.join(out, f'map{total}.yaml'), 'w').write(
        f"image: map.png\nresolution: 1.0\norigin: [0.0, 0.0, 0.0]\nlegend: legend{total}.txt\n"
        "obstacle_classes: [building]\n")
    # Dirichlet alpha for every feature: the present ones as in the paper's spirit, 1.5 else.
    feats = [c[0] for c in classes if c[0] != "building"]
    a = {"grass": 2.0, "asphalt": 4.0, "gravel": 1.5, "dirt": 1.2}
    open(os.path.join(out, f'alpha{total}.txt'), 'w').write(
        ",".join(f"{f}={a.get(f, 1.5)}" for f in feats))
demo_w = {"grass": -1, "asphalt": 0.5, "gravel": -0.5, "dirt": -1.5, "sand": -0.8, "mulch": -1.2,
          "concrete": 0.2, "rock-bed": -1.8}
open(os.path.join(out, 'weights.txt'), 'w').write(",".join(f"{p}={demo_w[p]}" for p in present))
free = lambda: next((c, r) for c, r in iter(lambda: (rng.randrange(n), rng.randrange(n)), None)
                    if labels[r][c] != "building")
with open(os.path.join(out, 'pairs.txt'), 'w') as f:
    for k in range(5):
        (c0, r0), (c1, r1) = free(), free()
        f.write(f'{c0 + 0.5},{n - 1 - r0 + 0.5} {c1 + 0.5},{n - 1 - r1 + 0.5}\n')
EOF
echo "demo,x,y" > "$OUT/demos.csv"
k=0
while read -r start goal; do
  "$BUILD/rabrl" --quiet plan --map "$OUT/map$((PRESENT + 1)).yaml" \
    --weights "$(cat "$OUT/weights.txt")" --start "$start" --goal "$goal" \
    --out "$OUT/plan$k.csv" > /dev/null
  tail -n +2 "$OUT/plan$k.csv" | awk -F, -v d="d$k" '{print d "," $5 "," $6}' >> "$OUT/demos.csv"
  k=$((k + 1))
done < "$OUT/pairs.txt"
RANKS=${RANKS:-1}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
best_of_runs() {
  local best=999999 start end ms ranks=$1
  shift
  local launch=("$BUILD/rabrl" --threads 2)
  [ "$ranks" -gt 1 ] && launch=(mpirun --oversubscribe -n "$ranks" "$BUILD/rabrl" --threads $(((2 + ranks - 1) / ranks)))
  for _ in $(seq "$RUNS"); do
    start=$(date +%s%N)
    "${launch[@]}" --quiet learn --demos "$OUT/demos.csv" --method rabrl "$@" > /dev/null
    end=$(date +%s%N)
    ms=$(((end - start) / 1000000))
    [ "$ms" -lt "$best" ] && best=$ms
  done
  echo "$best"
}
echo "| declared classes | features (seen) | prior | ranks x threads | rabrl learn (best of $RUNS) | solves | posterior table |"
echo "|---|---|---|---|---|---|---|"
for total in $TOTALS; do
  for prior in $PRIORS; do
    for ranks in $RANKS; do
      extra=()
      [ "$prior" = dirichlet ] && extra=(--alpha "$(cat "$OUT/alpha$total.txt")")
      model="$OUT/model-$total-$prior-$ranks"
      ms=$(best_of_runs "$ranks" --map "$OUT/map$total.yaml" --prior "$prior" "${extra[@]}" \
        --out "$model")
      table=$(grep -o '"posterior_table": *"[^"]*"' "$model/model.json" | cut -d'"' -f4)
      solves=$(grep -o '"solves": *[0-9]*' "$model/model.json" | grep -o '[0-9]*$')
      threads=$(((2 + ranks - 1) / ranks))
      [ "$ranks" -eq 1 ] && threads=2
      echo "| $total | $((total - 1)) ($PRESENT) | $prior | $ranks x $threads | $ms ms | $solves | $table |"
      [ "$ranks" = "$(echo $RANKS | cut -d' ' -f1)" ] || cmp -s "$model/posterior.csv" \
        "$OUT/model-$total-$prior-$(echo $RANKS | cut -d' ' -f1)/posterior.csv" ||
        echo "posterior.csv differs between ranks" >&2
    done
  done
done
