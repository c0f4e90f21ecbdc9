#!/usr/bin/env bash
# Installs the Debian 12 packages motionmill builds, tests and benchmarks with.
# Idempotent and non-interactive: does nothing when everything is already installed.
set -euo pipefail

packages=(
  cmake ninja-build g++ clang libclang-rt-14-dev
  libeigen3-dev libtbb-dev libhdf5-dev hdf5-tools libcli11-dev libtomlplusplus-dev libssl-dev
  googletest libgtest-dev libbenchmark-dev libdeflate-dev
  openmpi-bin python3 python3-numpy python3-scipy python3-h5py
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "setup: installing ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "setup: need root or sudo to install packages" >&2; exit 1; }
  sudo_cmd=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
