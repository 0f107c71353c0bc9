#!/usr/bin/env bash
# The main job of `make demo`.
set -euo pipefail
BUILD=${1:-build}
OUT=${OUT:-out/demo}
mkdir -p "$OUT"
if "$BUILD/rabrl" reproduce --help >/dev/null 2>&1; then
  "$BUILD/rabrl" reproduce --out "$OUT"
  echo
  echo "Report:  $OUT/report.md"
  echo "Figures: $OUT/*.png"
else
  M=examples/small/map.yaml
  "$BUILD/rabrl" info "$M"
  "$BUILD/rabrl" learn --map "$M" --demos examples/small/demos.csv --method rabrl --out "$OUT/rabrl"
  "$BUILD/rabrl" costmap --map "$M" --model "$OUT/rabrl/model.json" --out "$OUT/costmap"
  "$BUILD/rabrl" plan --map "$M" --model "$OUT/rabrl/model.json" --start 1,1 --goal 19,14 --out "$OUT/path.csv"
  "$BUILD/rabrl" evaluate --map "$M" --path "$OUT/path.csv" --danger mud
  echo "Outputs in $OUT"
fi
