#!/usr/bin/env bash
# `rabrl learn` end to end on a 512 x 512 map: W = {-2,-1,0,1} over 3 features (flat prior so
# that every vector is evaluated) x 5 demonstrations, on 2 threads (docs/benchmarks.md).
#   bench/learn_512.sh [BUILD] [OUT]
# Environment: N (the map's side, default 512), DRIVES (demonstrations, default 5), DATA_ONLY=1
# (write the map and demonstrations, time nothing: bench/single_solve_orders.sh uses it),
# ROUTE=1 (one route driven DRIVES times instead of random pairs: starts within 6 cells of each
# other, one goal; bench/expected_visits.sh's WORKLOAD=route).
# The map is random terrain like bench_solver's (8 x 8-cell blocks of grass, mud and asphalt,
# 20% single-cell obstacles, seeded); the 5 demonstrations are `rabrl plan` paths between seeded
# random free cells under w = (grass -1, mud -2, asphalt 0.5). Timed: the whole `rabrl learn`
# process (map and demonstrations read, posterior, model.json and posterior.csv written).
set -euo pipefail
BUILD=${1:-build}
OUT=${2:-out/bench-learn-512}
mkdir -p "$OUT"
/usr/bin/python3 - "$OUT" "${N:-512}" "${DRIVES:-5}" <<'EOF'
import os, random, struct, sys, zlib
out = sys.argv[1]
n, bs, drives = int(sys.argv[2]), 8, int(sys.argv[3])
rng = random.Random(42)
colors = [(0, 128, 0), (139, 69, 19), (128, 128, 128), (0, 0, 0)]
block = [[rng.randrange(3) for _ in range(n // bs + 1)] for _ in range(n // bs + 1)]
labels = [[3 if rng.random() < 0.2 else block[r // bs][c // bs] for c in range(n)]
          for r in range(n)]
raw = b''.join(b'\x00' + bytes(v for c in range(n) for v in colors[labels[r][c]])
               for r in range(n))
def chunk(t, d):
    return struct.pack('>I', len(d)) + t + d + struct.pack('>I', zlib.crc32(t + d) & 0xffffffff)
png = b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', n, n, 8, 2, 0, 0, 0))
png += chunk(b'IDAT', zlib.compress(raw, 6)) + chunk(b'IEND', b'')
open(os.path.join(out, 'map.png'), 'wb').write(png)
open(os.path.join(out, 'map.yaml'), 'w').write("""image: map.png
resolution: 1.0
origin: [0.0, 0.0, 0.0]
classes:
  - {name: grass, color: [0, 128, 0]}
  - {name: mud, color: [139, 69, 19]}
  - {name: asphalt, color: [128, 128, 128]}
  - {name: building, color: [0, 0, 0], obstacle: true}
""")
# Start and goal cells in world metres (row r is at y = n - 1 - r + 0.5 at 1 m per cell).
free = lambda: next((c, r) for c, r in iter(lambda: (rng.randrange(n), rng.randrange(n)), None)
                    if labels[r][c] != 3)
world = lambda c, r: f'{c + 0.5},{n - 1 - r + 0.5}'
with open(os.path.join(out, 'pairs.txt'), 'w') as f:
    if os.environ.get('ROUTE') == '1':
        # One route driven `drives` times: a start and a goal at least n / 2 apart, and the
        # other starts within 6 cells of the first.
        while True:
            (c0, r0), (c1, r1) = free(), free()
            if max(abs(c0 - c1), abs(r0 - r1)) >= n // 2:
                break
        starts = [(c0, r0)]
        while len(starts) < drives:
            c, r = c0 + rng.randint(-6, 6), r0 + rng.randint(-6, 6)
            if 0 <= c < n and 0 <= r < n and labels[r][c] != 3 and (c, r) not in starts:
                starts.append((c, r))
        for c, r in starts:
            f.write(f'{world(c, r)} {world(c1, r1)}\n')
    else:
        for k in range(drives):
            (c0, r0), (c1, r1) = free(), free()
            f.write(f'{world(c0, r0)} {world(c1, r1)}\n')
EOF
echo "demo,x,y" > "$OUT/demos.csv"
k=0
while read -r start goal; do
  "$BUILD/rabrl" --quiet plan --map "$OUT/map.yaml" --weights grass=-1,mud=-2,asphalt=0.5 \
    --start "$start" --goal "$goal" --out "$OUT/plan$k.csv" > /dev/null
  tail -n +2 "$OUT/plan$k.csv" | awk -F, -v d="d$k" '{print d "," $5 "," $6}' >> "$OUT/demos.csv"
  k=$((k + 1))
done < "$OUT/pairs.txt"
[ "${DATA_ONLY:-0}" = 1 ] && exit 0
# The model without tau (the paper's W^D, tau fixed at 1) and the default model (gauge seen-max,
# tau marginalised over [1, 64]), in the same script so that the ratio is on one machine state.
time_learn() {
  local start end
  start=$(date +%s%N)
  "$BUILD/rabrl" --quiet --threads 2 learn --map "$OUT/map.yaml" --demos "$OUT/demos.csv" \
    --method rabrl --prior flat "$@" > /dev/null
  end=$(date +%s%N)
  echo $(((end - start) / 1000000))
}
# The baseline of the 2x target: the model before tau as the command ran when the target was set
# (geometric sweep orders, the default then); the same in the cost orders (today's default);
# and the default model.
base=$(time_learn --gauge none --tau 1 --sweep-order geometric --out "$OUT/model-tau1")
base_cost=$(time_learn --gauge none --tau 1 --out "$OUT/model-tau1-cost")
full=$(time_learn --out "$OUT/model")
echo "rabrl learn, 512^2, 5 demonstrations, 2 threads: tau fixed at 1 and W^D (64 vectors), geometric orders: $base ms"
echo "the same in cost orders (the default): $base_cost ms"
echo "the default model, tau marginalised (37 gauge vectors): $full ms ($(awk "BEGIN {printf \"%.2f\", $full / $base}")x the first, $(awk "BEGIN {printf \"%.2f\", $full / $base_cost}")x the second)"
grep -o '"evaluations": *[0-9]*' "$OUT/model/model.json" || true
