#!/usr/bin/env bash
# The main job of `make demo`: the paper's experiment on a generated village.
set -euo pipefail
BUILD=${1:-build}
OUT=${OUT:-out/demo}
mkdir -p "$OUT"
"$BUILD/rabrl" reproduce --out "$OUT"
echo
echo "Report:  $OUT/report.md"
echo "Figures: $OUT/fig_world.png $OUT/fig_trajectories_T1.png (T2, T3) $OUT/fig_scatter.png $OUT/fig_marginals.png"
echo "Maps and demonstrations the other commands can read: $OUT/world/"
