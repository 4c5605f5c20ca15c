#!/usr/bin/env bash
# Installs what tendon needs on a fresh Debian/Ubuntu machine (apt; sudo when
# not root). Installs only what is missing. clang builds the sanitizer tree
# and the fuzz harnesses; MuJoCo (libmujoco-dev, whose CMake configuration
# needs libqhull-dev and libgl-dev) the second plant, tendon::mujoco.
set -euo pipefail
pkgs=(cmake ninja-build g++ libeigen3-dev libgtest-dev libbenchmark-dev libcli11-dev nlohmann-json3-dev
      libglpk-dev python3-matplotlib python3-numpy python3-scipy python3-pytest pybind11-dev python3-pybind11 python3-dev
      clang-format clang libclang-rt-14-dev libmujoco-dev libqhull-dev libgl-dev)
if [ "${TENDON_FIRMWARE:-1}" = 1 ]; then
  pkgs+=(gcc-arm-none-eabi libstdc++-arm-none-eabi-newlib qemu-system-arm)
fi
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  echo "setup: installing ${missing[*]}" >&2
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi
