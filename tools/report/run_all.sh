#!/usr/bin/env bash
# The paper's evaluation in one command, on the simulator: identifies the pad (the firmware's
# probe and slide tasks in lockstep, tools/sysid, plot_sysid.py), runs the tracking grid
# (tools/experiments/grid.py), the solver comparison (to_benchmark --mpc) and the wake-up
# jitter (rt_jitter), then writes the report (tools/report/report.py): OUT/report.md and
# OUT/figures/, with every input in OUT/inputs/.
#
#   tools/report/run_all.sh [--quick] [--out DIR] [--build-dir DIR]
#
# --quick: the grid's quick variant (5 s per run, lockstep), 100 MPC solves and 2 s of jitter
# instead of 1000 and 10 s: about 2 minutes instead of about 12. Needs the release build
# (tools/scripts/demo.sh or test.sh make it). Exit status: 0 written (a failed grid check is
# in the report, not an error), 1 a step failed, 2 bad arguments.
set -euo pipefail
source_dir="$(cd "$(dirname "$0")/../.." && pwd)"
quick=0
out=""
build="$source_dir/build/release"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --quick) quick=1 ;;
    --out) out="${2:?--out needs a value}"; shift ;;
    --build-dir) build="${2:?--build-dir needs a value}"; shift ;;
    -h|--help) sed -n '2,13p' "$0"; exit 0 ;;
    *) echo "run_all.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
[[ -n "$out" ]] || out="$source_dir/build/report$([[ $quick == 1 ]] && echo -quick)"
tools="$build/tools"
for exe in demo sysid to_benchmark rt_jitter; do
  [[ -x "$tools/$exe" ]] || { echo "run_all.sh: no $tools/$exe (build release first)" >&2; exit 1; }
done
python=/usr/bin/python3  # Debian's, with python3-numpy and python3-matplotlib
in="$out/inputs"
rm -rf "$in"
mkdir -p "$in/sysid" "$in/grid" "$in/benchmark" "$in/timing"
step() { echo "== $*"; }

step "identification: probe and slide on the static pad (lockstep)"
for task in probe slide; do
  "$tools/demo" --task "$task" --clock lockstep --out "$in/sysid/$task" >"$in/sysid/$task.log"
done
"$tools/sysid" --probe "$in/sysid/probe/firmware.csv" --slide "$in/sysid/slide/firmware.csv" \
  --json "$in/sysid/sysid.json" --plot-data "$in/sysid/data" | tee "$in/sysid/sysid.txt"
# The truth: the simulated pad of the probe run, as kuka_sim reports it.
"$python" -c '
import json, sys
pad = json.load(open(sys.argv[1]))["pad"]
json.dump({"young_modulus_pa": pad["young_modulus_pa"], "mu": pad["friction"],
           "k_d": pad["damping"], "source": "kuka_sim --json pad"}, sys.stdout)' \
  "$in/sysid/probe/sim.json"  >"$in/sysid/truth.json"
"$python" "$source_dir/tools/scripts/plot_sysid.py" --data "$in/sysid/data" \
  --json "$in/sysid/sysid.json" --out "$in/sysid/fit.png"

step "tracking grid"
grid_args=()
[[ $quick == 1 ]] && grid_args+=(--quick)
"$python" "$source_dir/tools/experiments/grid.py" "${grid_args[@]}" --build-dir "$build" \
  --out "$in/grid"

step "solver comparison"
solves=1000
[[ $quick == 1 ]] && solves=100
"$tools/to_benchmark" --mpc --mpc-solves "$solves" --csv "$in/benchmark/to_benchmark.csv" \
  --png "$in/benchmark/to_benchmark.png" --json "$in/benchmark/to_benchmark.json" \
  >"$in/benchmark/to_benchmark.txt"

step "wake-up jitter"
seconds=10
[[ $quick == 1 ]] && seconds=2
"$tools/rt_jitter" --duration-s "$seconds" --mlock --policy ignore \
  --json "$in/timing/rt_jitter.json" >"$in/timing/rt_jitter.txt"

"$python" - "$in/run.json" "$quick" "$source_dir" <<'EOF'
import datetime, json, os, platform, subprocess, sys
path, quick, source = sys.argv[1], sys.argv[2] == "1", sys.argv[3]
try:
    commit = subprocess.run(["git", "-C", source, "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True, check=True).stdout.strip()
except (OSError, subprocess.CalledProcessError):
    commit = "-"
machine = f"{platform.node()}, {os.cpu_count()} CPUs, Linux {platform.release()}"
json.dump({"date": datetime.datetime.now().strftime("%Y-%m-%d %H:%M"), "commit": commit,
           "machine": machine, "variant": "quick" if quick else "full"}, open(path, "w"))
EOF
step "report"
"$python" "$source_dir/tools/report/report.py" --inputs "$in" --out "$out"
