# Sourced by the bench scripts (HERE: the bench folder).
# `ms CMD ARGS...` runs the command (stdout discarded) and prints its wall time in whole
# milliseconds.
ms() {
  local start end
  start=$(date +%s%N)
  "$@" > /dev/null
  end=$(date +%s%N)
  echo $(((end - start) / 1000000))
}
# `single_solve_workloads BUILD OUT`: bench/learn_512.sh's map and demonstrations at 1024^2 in
# OUT/1024 and at 512^2 in OUT/512 (the single-solve benchmarks' workloads).
single_solve_workloads() {
  N=1024 DATA_ONLY=1 "$HERE/learn_512.sh" "$1" "$2/1024"
  N=512 DATA_ONLY=1 "$HERE/learn_512.sh" "$1" "$2/512"
}
# `route_workloads BUILD OUT`: the same terrain at 1024^2 in OUT/1024 and 512^2 in OUT/512 with
# one route driven DRIVES times (default 8; learn_512.sh's ROUTE=1): the flows in lanes across
# drives (docs/benchmarks.md "Flows in lanes across drives").
route_workloads() {
  N=1024 DRIVES=${DRIVES:-8} ROUTE=1 DATA_ONLY=1 "$HERE/learn_512.sh" "$1" "$2/1024"
  N=512 DRIVES=${DRIVES:-8} ROUTE=1 DATA_ONLY=1 "$HERE/learn_512.sh" "$1" "$2/512"
}
# `timed_learn LABEL TIME_FILE RABRL ARGS...`: runs `RABRL --quiet --threads 2 learn ARGS...`
# (ARGS must include --out DIR) under /usr/bin/time and prints one line: LABEL, the seconds,
# the peak memory, and the solves and sweeps from DIR/model.json.
timed_learn() {
  local label=$1 tfile=$2 bin=$3 out="" prev="" a secs kb
  shift 3
  for a in "$@"; do
    [ "$prev" = "--out" ] && out=$a
    prev=$a
  done
  /usr/bin/time -f "%e %M" -o "$tfile" "$bin" --quiet --threads 2 learn "$@" > /dev/null
  read -r secs kb < "$tfile"
  /usr/bin/python3 - "$out/model.json" "$label" "$secs" "$kb" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
label, secs, kb = sys.argv[2:]
print(f"{label}: {float(secs):.1f} s, peak {int(kb) / 1024:.0f} MiB, {j['solves']} solves "
      f"({j.get('corridor_solves', 0)} in corridors), {j['sweeps']} sweeps "
      f"({j.get('map_sweeps', float('nan')):.0f} of the whole map's worth), "
      f"{j['sweeps'] / j['solves']:.2f} per solve")
PY
}
