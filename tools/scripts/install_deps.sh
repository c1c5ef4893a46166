#!/usr/bin/env bash
# Installs what the project needs on a fresh Debian 12 machine (only what is missing).
set -euo pipefail
packages=(build-essential cmake g++ libeigen3-dev libgtest-dev libgmock-dev libbenchmark-dev
          liborocos-kdl-dev coinor-libipopt-dev libboost-dev pkg-config clang-format clang-tidy
          python3-matplotlib rt-tests protobuf-compiler libprotobuf-dev clang
          libmujoco-dev libqhull-dev libcli11-dev nlohmann-json3-dev)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  sudo_cmd=()
  [[ $(id -u) -eq 0 ]] || sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq "${missing[@]}"
fi
