#!/usr/bin/env bash
# The model issue's study on Warcraft III maps with swamp (docs/experiment.md):
#   bench/wc3_study.sh [BUILD] [WC3_DIR] [SEEDS]
# WC3_DIR holds MovingAI .map files (default: tests/data/movingai/wc3, the Moving AI Lab's
# Warcraft III maps with swamp; tests/data/README.md); the maps that contain swamp ('S') are used.
set -euo pipefail
BUILD=${1:-build}
DIR=${2:-$(dirname "$0")/../tests/data/movingai/wc3}
SEEDS=${3:-"1 2 3"}
maps=()
for f in "$DIR"/*.map; do
  if awk 'NR > 4 && /S/ { found = 1; exit } END { exit !found }' "$f"; then maps+=("$f"); fi
done
if [ ${#maps[@]} -eq 0 ]; then
  echo "wc3_study.sh: no map with swamp in $DIR" >&2
  exit 1
fi
for s in $SEEDS; do
  echo "### seed $s"
  echo
  "$BUILD/bench/wc3_study" --seed "$s" "${maps[@]}"
  echo
done
