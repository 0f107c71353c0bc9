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
