#!/usr/bin/env bash
# Installs the Debian packages rabrl needs. Idempotent: installs only what is missing.
# As root it runs apt-get; otherwise it prints the one command to run.
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config
  libeigen3-dev          # dense linear solves for the exact oracles (tests)
  libcli11-dev           # command-line parsing
  nlohmann-json3-dev     # model.json, likelihood output
  libyaml-cpp-dev        # map YAML (map_server style)
  libstb-dev             # PNG read/write
  libhwy-dev             # SIMD exp/log with runtime dispatch
  libboost-math-dev      # Student t distribution for Welch's t-test
  libgtest-dev libgmock-dev
  libbenchmark-dev
  python3-numpy          # reference solver (bench/reference) and figures
  python3-matplotlib     # figures of `rabrl reproduce`
  python3-dev pybind11-dev  # the Python package (python/, docs/python.md)
  python3-pytest         # its tests
  python3-scipy          # bench/broil_compare.py (BROIL's LP with HiGHS)
  librosbag-storage-dev libnav-msgs-dev libgeometry-msgs-dev pluginlib-dev  # ROS 1 bags (rabrl demos --bag)
  libroscpp-dev python3-rosmaster  # rabrl_node (ROS 1) and its test's master
  libopenmpi-dev openmpi-bin  # mpirun -n N rabrl learn (docs/scale.md, "Sharding")
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

if [ "$(id -u)" -eq 0 ]; then
  echo "install-deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "install-deps: missing packages; run:"
  echo "  sudo apt-get install -y ${missing[*]}"
  exit 1
fi
