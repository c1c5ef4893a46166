#!/usr/bin/env bash
# The main job (until the closed loop against the simulator exists): install, build release,
# run the model demo, then the planner: the paper's solver comparison on the 3 N circle and
# 1000 receding-horizon ADMM solves along it (results in build/release/to_benchmark.*).
set -euo pipefail
cd "$(dirname "$0")/../.."
tools/scripts/install_deps.sh
cmake --preset release >/dev/null
cmake --build --preset release --target model_demo to_benchmark
./build/release/tools/model_demo "$@"
out=build/release/to_benchmark
./build/release/tools/to_benchmark --mpc --csv "$out.csv" --json "$out.json" --png "$out.png"
echo "wrote $out.csv, $out.json, $out.png"
