#!/usr/bin/env bash
# The main job: install what is missing, build release, run the closed loop against the
# simulator (tools/demo: kuka_sim on the paper's pulsing pad and the firmware, real-time paced,
# mpc_fc on the 20 s circle by default), print the tracking RMSE and write the plot and logs
# (build/demo-<task>-<mode>/). Arguments go to the demo (demo --help: --task, --mode,
# --pulsation-mm, --json, --clock lockstep for a run immune to the machine's load).
set -euo pipefail
cd "$(dirname "$0")/../.."
tools/scripts/install_deps.sh
cmake --preset release >/dev/null
cmake --build --preset release --target demo firmware_main kuka_sim
status=0
./build/release/tools/demo "$@" || status=$?
echo "The paper's whole evaluation (identification, the 3 x 2 x 3 tracking grid, the solver"
echo "comparison, timing) in one report: tools/report/run_all.sh [--quick] -> build/report/report.md"
exit "$status"
