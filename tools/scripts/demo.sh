#!/usr/bin/env bash
# The main job (until the closed loop against the simulator exists): install, build release,
# run the model demo.
set -euo pipefail
cd "$(dirname "$0")/../.."
tools/scripts/install_deps.sh
cmake --preset release >/dev/null
cmake --build --preset release --target model_demo
./build/release/tools/model_demo "$@"
