#!/usr/bin/python3
"""Soak: the firmware against kuka_sim in real time for a given time, looping the tasks.

Runs tools/demo (kuka_sim and the firmware as two processes on loopback, paced by the wall
clock, the pad pulsing) for circle, eight and line in turn until --minutes have passed (the run
under way is finished). Each run is a new firmware process and a new kuka_sim process: the
firmware runs one task per process, and a fresh robot session per run starts every task from
the same place. At the end it prints, summed over the runs from the firmware's summaries
(firmware.json) and the simulator's (sim.json):

  allocations after start-up, log records dropped / not written / past the size cap,
  deadline misses (FRI late + missed), the robot's view of the answers (issue 16 section 9:
  late answers over the robot's command timeout; and, not failed on, answer gaps over it,
  control-thread stalls, wake-up stalls, late robot messages), faults (none is injected: any
  is one too many), runs
  not completed, the simulator's late and lost commands and commanding ends, and per
  histogram (control cycle, receive wait, answer latency from the kernel stamp) the median of
  the runs' p50, the worst p99 and p99.9 and the worst max [us]. The timing figures are judged
  in real time only (in lockstep robot time waits for the firmware).

Logs are bounded by one run: each run's folder (the demo's CSV logs, truth, plot) is deleted
once read, but for failed runs (the first --keep-failed of them). The aggregate goes to
OUT/soak.json and each run's figures to OUT/runs.jsonl.

usage: /usr/bin/python3 soak.py [--minutes M] [--build-dir DIR | --demo EXE] [--out DIR]
           [--tasks LIST] [--pulsation-mm X] [--duration S] [--clock realtime|lockstep]
           [--runs N] [--keep-failed N] [--demo-arg=ARG ...]
exit status: 0 every figure clean, 1 one is not (each named), 2 bad arguments or no demo
"""
import argparse
import json
import math
import os
import re
import shutil
import statistics
import subprocess
import sys
import time

TASKS = ("circle", "eight", "line")
# Counters that must stay 0 over the soak: (name in the report, where in a run's figures).
MUST_BE_ZERO = (
    "allocations_after_init", "log_records_dropped", "log_write_errors", "log_records_capped",
    "deadline_misses", "late_answers", "faults", "runs_failed",
    "sim_late_commands", "sim_lost_commands", "sim_commanding_ends", "sim_faults_injected")
# Timing figures, judged in real time only: in lockstep robot time waits for the firmware (an
# inline solve after the answer leaves the simulator's next message queued for milliseconds), so
# they are not what a robot would see.
TIMING = ("deadline_misses", "late_answers", "sim_late_commands")
# Told apart for the reader (which side was late), not failed on by themselves: a stall or a
# late robot message that made no answer late is within what the robot accepts, and an answer
# gap over the timeout is also one the robot made by sending late (the simulator's counts judge
# what the robot saw).
INFORMATION = ("control_stalls", "wake_stalls", "robot_late", "answer_gaps_over_timeout")
HISTOGRAMS = (("control_cycle_us", ("control_cycle_us",)),
              ("receive_wait_us", ("receive_wait_us",)),
              ("answer_us", ("robot_timing", "answer_us")))


def load_json(path: str) -> dict:
    """A summary file; a bare nan/inf reads as None, a missing or broken file as {}."""
    try:
        with open(path) as f:
            text = f.read()
        return json.loads(re.sub(r"(?<=[:\[,\s])-?(nan|inf)\b", "null", text))
    except (OSError, ValueError):
        return {}


def dig(d: dict, keys: tuple, default=None):
    for k in keys:
        if not isinstance(d, dict) or k not in d:
            return default
        d = d[k]
    return d


def count(value) -> int:
    return int(value) if isinstance(value, (int, float)) and math.isfinite(value) else 0


def run_figures(task: str, status: int, fw: dict, sim: dict, wall_s: float) -> dict:
    """One run's figures from its two summaries (empty ones when a process left none)."""
    timing = fw.get("robot_timing") or {}
    faults = fw.get("faults") or ""
    failed = status != 0 or not fw.get("completed") or bool(fw.get("error")) or not sim
    row = {
        "task": task, "exit_status": status, "completed": bool(fw.get("completed")),
        "wall_seconds": round(wall_s, 2), "sim_seconds": dig(fw, ("sim_seconds",), 0.0),
        "cycles": count(fw.get("cycles")), "error": fw.get("error", "no firmware summary"),
        "rt_kernel": fw.get("rt_kernel"), "idle_poll": fw.get("idle_poll"),
        "fault_list": faults,
        "faults": (len(faults.split()) if faults else 0) + (0 if fw else 1),
        "runs_failed": 1 if failed else 0,
        "allocations_after_init": count(fw.get("allocations_after_init")),
        "log_records_dropped": count(fw.get("log_records_dropped")),
        "log_write_errors": count(fw.get("log_write_errors")),
        "log_records_capped": count(fw.get("log_records_capped")),
        "log_records_written": count(fw.get("log_records_written")),
        "deadline_misses": count(fw.get("deadline_misses")),
        "late_answers": count(timing.get("late_answers")),
        "answer_gaps_over_timeout": count(timing.get("answer_gaps_over_timeout")),
        "control_stalls": count(timing.get("control_stalls")),
        "wake_stalls": count(timing.get("wake_stalls")),
        "robot_late": count(timing.get("robot_late")),
        "max_answer_gap_us": dig(timing, ("max_answer_gap_us",), 0.0),
        "max_robot_wait_us": dig(timing, ("max_robot_wait_us",), 0.0),
        "late_answer_events": timing.get("late_answer_events") or [],
        "sim_late_commands": count(sim.get("late")),
        "sim_lost_commands": count(sim.get("lost_commands")),
        "sim_commanding_ends": max(count(sim.get("commanding_ends")) - 1, 0),
        "sim_faults_injected": count(sim.get("faults_injected")),
        "sim_skipped_periods": count(sim.get("skipped_periods")),
    }
    for name, keys in HISTOGRAMS:
        h = dig(fw, keys, {}) or {}
        row[name] = {k: h.get(k) for k in ("p50", "p99", "p999", "max")}
    return row


def aggregate(rows: list, clock: str = "realtime") -> dict:
    """The soak's figures over its runs: sums of the counters, the histograms' median p50 and
    worst p99, p99.9 and max over the runs."""
    out = {"clock": clock, "runs": len(rows),
           "runs_completed": sum(1 for r in rows if r["completed"]),
           "tasks": sorted({r["task"] for r in rows}),
           "wall_seconds": round(sum(r["wall_seconds"] for r in rows), 1),
           "robot_seconds": round(sum(float(r["sim_seconds"] or 0.0) for r in rows), 1),
           "cycles": sum(r["cycles"] for r in rows)}
    for name in MUST_BE_ZERO + INFORMATION + ("log_records_written", "sim_skipped_periods"):
        out[name] = sum(r[name] for r in rows)
    out["max_answer_gap_us"] = max((r["max_answer_gap_us"] or 0.0 for r in rows), default=0.0)
    out["max_robot_wait_us"] = max((r["max_robot_wait_us"] or 0.0 for r in rows), default=0.0)
    for name, _ in HISTOGRAMS:
        def values(key):
            return [r[name][key] for r in rows if isinstance(r[name].get(key), (int, float))]
        p50 = values("p50")
        out[name] = {"median_p50": statistics.median(p50) if p50 else None,
                     "worst_p99": max(values("p99"), default=None),
                     "worst_p999": max(values("p999"), default=None),
                     "worst_max": max(values("max"), default=None)}
    out["fault_list"] = [f"run {i + 1} ({r['task']}): {r['fault_list'] or r['error']}"
                         for i, r in enumerate(rows) if r["faults"] or r["runs_failed"]]
    out["late_answer_events"] = [dict(e, run=i + 1, task=r["task"])
                                 for i, r in enumerate(rows) for e in r["late_answer_events"]]
    return out


def problems(agg: dict) -> list:
    """What makes the soak fail, each named with its count."""
    judged = [n for n in MUST_BE_ZERO if agg["clock"] == "realtime" or n not in TIMING]
    out = [f"{name} = {agg[name]}" for name in judged if agg[name] != 0]
    if agg["runs"] == 0:
        out.append("no run")
    return out


def report(agg: dict) -> str:
    lines = [f"soak ({agg['clock']}): {agg['runs']} runs ({agg['runs_completed']} completed) of "
             f"{', '.join(agg['tasks'])}, {agg['wall_seconds']:.0f} s wall, "
             f"{agg['robot_seconds']:.0f} s robot time, {agg['cycles']} control cycles"]
    for name in MUST_BE_ZERO:
        note = " (not judged in lockstep)" if agg["clock"] != "realtime" and name in TIMING else ""
        lines.append(f"  {name:28s} {agg[name]}{note}")
    lines.append("  (which side was late)")
    for name in INFORMATION:
        lines.append(f"  {name:28s} {agg[name]}")
    lines.append(f"  {'max_answer_gap_us':28s} {agg['max_answer_gap_us']}")
    lines.append(f"  {'max_robot_wait_us':28s} {agg['max_robot_wait_us']}")
    lines.append(f"  {'sim_skipped_periods':28s} {agg['sim_skipped_periods']}")
    lines.append("  histogram [us]        median p50  worst p99  worst p99.9  worst max")
    for name, _ in HISTOGRAMS:
        h = agg[name]
        cells = [("-" if h[k] is None else f"{h[k]:.1f}")
                 for k in ("median_p50", "worst_p99", "worst_p999", "worst_max")]
        lines.append(f"  {name:20s} {cells[0]:>11s} {cells[1]:>10s} {cells[2]:>12s} "
                     f"{cells[3]:>10s}")
    for f in agg["fault_list"]:
        lines.append(f"  failed: {f}")
    for e in agg["late_answer_events"][:20]:
        lines.append(f"  late answer: run {e['run']} ({e['task']}) t={e.get('t')} s "
                     f"state={e.get('state')} answer={e.get('answer_us')} us "
                     f"wait={e.get('wait_us')} us robot_wait={e.get('robot_wait_us')} us")
    return "\n".join(lines)


def run_one(demo: str, run_dir: str, task: str, args) -> dict:
    if os.path.exists(run_dir):
        shutil.rmtree(run_dir)
    os.makedirs(run_dir)
    cmd = [demo, "--task", task, "--pulsation-mm", f"{args.pulsation_mm:g}", "--out", run_dir,
           "--clock", args.clock]
    if args.duration is not None:
        cmd += ["--duration", f"{args.duration:g}"]
    cmd += args.demo_arg
    start = time.monotonic()
    with open(os.path.join(run_dir, "demo.log"), "w") as log:
        status = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT).returncode
    wall = time.monotonic() - start
    return run_figures(task, status, load_json(os.path.join(run_dir, "firmware.json")),
                       load_json(os.path.join(run_dir, "sim.json")), wall)


def main() -> int:
    here = os.path.dirname(os.path.abspath(__file__))
    source = os.path.dirname(os.path.dirname(here))
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--minutes", type=float, default=30.0,
                        help="wall time to soak (default 30); the run under way is finished")
    parser.add_argument("--runs", type=int, help="this many runs instead of --minutes")
    parser.add_argument("--build-dir", default=os.path.join(source, "build", "release"),
                        help="where tools/demo was built (default build/release)")
    parser.add_argument("--demo", help="the demo executable (default BUILD_DIR/tools/demo)")
    parser.add_argument("--out", default=os.path.join(source, "build", "soak"),
                        help="soak.json, runs.jsonl and failed runs (default build/soak)")
    parser.add_argument("--tasks", default=",".join(TASKS),
                        help="tasks in turn (default circle,eight,line)")
    parser.add_argument("--pulsation-mm", type=float, default=3.0,
                        help="pad pulsation at 1 Hz (default 3, the paper's)")
    parser.add_argument("--duration", type=float,
                        help="[s] of tracking per run (default: the path's period, 20 s)")
    parser.add_argument("--clock", choices=("realtime", "lockstep"), default="realtime",
                        help="realtime (default, the soak); lockstep for a quick check")
    parser.add_argument("--keep-failed", type=int, default=5,
                        help="failed runs' folders kept (default 5); the others are deleted")
    parser.add_argument("--demo-arg", action="append", default=[],
                        help="passed on to each demo run (repeat), e.g. --demo-arg=--spin-wait")
    args = parser.parse_args()
    tasks = [t for t in args.tasks.split(",") if t]
    if not tasks or any(t not in TASKS for t in tasks):
        parser.error(f"--tasks: a comma-separated list of {', '.join(TASKS)}")
    if not (args.minutes >= 0) or (args.runs is not None and args.runs < 1):
        parser.error("--minutes >= 0, --runs >= 1")
    if args.duration is not None and not (args.duration > 0):
        parser.error("--duration must be > 0")
    demo = args.demo or os.path.join(args.build_dir, "tools", "demo")
    if not os.access(demo, os.X_OK):
        print(f"soak: no demo at {demo} (build the release preset first)", file=sys.stderr)
        return 2
    os.makedirs(args.out, exist_ok=True)

    rows = []
    kept = 0
    start = time.monotonic()
    with open(os.path.join(args.out, "runs.jsonl"), "w") as runs_file:
        while True:
            task = tasks[len(rows) % len(tasks)]
            run_dir = os.path.join(args.out, f"run-{len(rows) + 1:04d}-{task}")
            row = run_one(demo, run_dir, task, args)
            rows.append(row)
            runs_file.write(json.dumps(row) + "\n")
            runs_file.flush()
            bad = problems(aggregate([row], args.clock))
            if bad and kept < args.keep_failed:
                kept += 1
            else:
                shutil.rmtree(run_dir, ignore_errors=True)
            elapsed = time.monotonic() - start
            print(f"soak: run {len(rows)} {task}: exit {row['exit_status']}, "
                  f"{'completed' if row['completed'] else 'NOT completed'}, late answers "
                  f"{row['late_answers']}, deadline misses {row['deadline_misses']}, "
                  f"{elapsed / 60:.1f} min", flush=True)
            if (len(rows) >= args.runs) if args.runs is not None else (
                    elapsed >= 60.0 * args.minutes):
                break

    agg = aggregate(rows, args.clock)
    bad = problems(agg)
    agg["problems"] = bad
    with open(os.path.join(args.out, "soak.json"), "w") as f:
        json.dump(agg, f, indent=1)
    print(report(agg))
    print("soak: " + ("clean" if not bad else "FAILED: " + "; ".join(bad)))
    return 0 if not bad else 1


if __name__ == "__main__":
    sys.exit(main())
