#!/usr/bin/python3
"""The paper's tracking grid (its Tables II and III, Figs. 8-9) re-run on this code.

Runs tools/demo (kuka_sim and the firmware as two processes on loopback) for every combination
of path (circle, eight, line), surface (static; pulsing 1 Hz / 3 mm) and mode (offline: the
optimised open-loop trajectory on the robot's joint impedance alone; offline_fc: the same with
the admittance force controller; mpc_fc: MPC + force control), each scored on the simulator's
ground truth, and writes to OUT:

  grid.md     a table per surface in the paper's layout (path RMSE [m] and force RMSE [N] per
              path, a row per mode), the paper's values beside ours, and the checks below
  grid.csv    one row per run (scores, completion, faults, MPC rate, control-cycle timing)
  grid.json   the same rows and the checks, for tools/report
  runs/<path>-<surface>-<mode>/   each run's demo output: plot.png (path and force against
              their references: tracked vs commanded path; normal and frictional force,
              true, measured and predicted by the plan's model), score.json, summary.json, logs

The full grid is real-time paced with each path's 20 s period. --quick (for CI) tracks
QUICK_SECONDS of each path in lockstep: the simulator waits for each answer, so a loaded
machine makes it slower, not different, and --jobs runs may go side by side (default 2 with
--quick; real-time runs go one at a time, as two would disturb each other's timing).

Checks (the paper's qualitative result and the firmware issue's targets), with --check the exit
status: every run completed; offline_fc beats offline on force on every path and surface; under
pulsation mpc_fc beats offline_fc on both path and force; mpc_fc meets the targets. "Beats"
allows a loose margin: the better one's RMSE <= (1 + --margin) x the other's.

usage: /usr/bin/python3 grid.py [--quick] [--build-dir DIR | --demo EXE] [--out DIR] [--check]
           [--margin X] [--clock realtime|lockstep] [--duration S] [--jobs N] [--tasks LIST]
           [--modes LIST] [--contact hertz|mujoco] [--solver admm|rti]
exit status: 0 done (and the checks pass with --check), 1 a run or a check failed,
             2 bad arguments or a missing executable
"""
import argparse
import concurrent.futures
import csv
import json
import math
import os
import re
import subprocess
import sys
import time

TASKS = ("circle", "eight", "line")
MODES = ("offline", "offline_fc", "mpc_fc")
CONTACTS = ("hertz", "mujoco")  # kuka_sim --contact: the planner's own law, MuJoCo's
SOLVERS = ("admm", "rti")  # firmware --solver: the paper's ADMM, a plan every control cycle
SURFACES = (("static", 0.0), ("pulsing", 3.0))  # [mm] pulsation amplitude at 1 Hz
QUICK_SECONDS = 5.0  # [s] of tracking per run in --quick
MODE_LABEL = {"offline": "without FC", "offline_fc": "with FC", "mpc_fc": "MPC + FC"}
# The paper's RMSE (path [m], force [N]) on its robot: Table III (static surface) and Table II
# (1 Hz pulsation); paths 1-3 are the circle, the eight and the line. "without FC" static path
# 0.284-0.392 m is as printed (larger than the path itself: likely a slip of the decimal point).
PAPER = {
    "static": {
        "offline": {"circle": (0.284, 1.042), "eight": (0.392, 1.328), "line": (0.302, 0.891)},
        "offline_fc": {"circle": (0.0183, 0.384), "eight": (0.0258, 0.481),
                       "line": (0.0172, 0.0273)},
        "mpc_fc": {"circle": (0.0164, 0.283), "eight": (0.0191, 0.319), "line": (0.0233, 0.0084)},
    },
    "pulsing": {
        "offline": {"circle": (0.0142, 2.723), "eight": (0.0264, 2.470), "line": (0.0075, 1.377)},
        "offline_fc": {"circle": (0.0839, 1.095), "eight": (0.0757, 1.289),
                       "line": (0.0187, 0.8450)},
        "mpc_fc": {"circle": (0.0258, 0.573), "eight": (0.0384, 0.852), "line": (0.0153, 0.3230)},
    },
}
# The firmware issue's targets for mpc_fc in simulation: (path [m], force [N]) per surface.
TARGETS = {"static": (0.002, 0.1), "pulsing": (0.003, 0.3)}
CSV_COLUMNS = ("task", "surface", "pulsation_mm", "mode", "contact", "solver", "completed",
               "exit_status", "rmse_path_m", "rmse_force_n", "max_force_n", "tracking_seconds",
               "mpc_rate_hz", "cycle_p50_us", "cycle_p99_us", "cycle_max_us", "deadline_misses",
               "faults", "wall_seconds", "figure")


def load_json(path: str) -> dict:
    """A summary written by printf or by json: a bare nan/inf reads as None."""
    with open(path) as f:
        text = f.read()
    return json.loads(re.sub(r"(?<=[:\[,\s])-?(nan|inf)\b", "null", text))


def number(value) -> float:
    return float(value) if isinstance(value, (int, float)) else float("nan")


def demo_command(demo: str, run_dir: str, summary_path: str, task: str, pulsation: float,
                 mode: str, clock: str, duration: float | None, contact: str,
                 solver: str | None) -> list:
    """The demo's command line of one run (solver None: the firmware's default)."""
    cmd = [demo, "--task", task, "--mode", mode, "--pulsation-mm", f"{pulsation:g}", "--out",
           run_dir, "--json", summary_path, "--clock", clock]
    if duration is not None:
        cmd += ["--duration", f"{duration:g}"]
    if solver is not None:
        cmd += ["--solver", solver]
    return cmd + ["--sim", f"--contact {contact}"]


def run_one(demo: str, out: str, task: str, surface: str, pulsation: float, mode: str,
            clock: str, duration: float | None, contact: str = "hertz",
            solver: str | None = None) -> dict:
    run_dir = os.path.join(out, "runs", f"{task}-{surface}-{mode}")
    os.makedirs(run_dir, exist_ok=True)
    summary_path = os.path.join(run_dir, "summary.json")
    if os.path.exists(summary_path):
        os.remove(summary_path)  # a stale one must not score this run
    cmd = demo_command(demo, run_dir, summary_path, task, pulsation, mode, clock, duration,
                       contact, solver)
    start = time.monotonic()
    with open(os.path.join(run_dir, "demo.log"), "w") as log:
        status = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT).returncode
    wall = time.monotonic() - start
    summary = load_json(summary_path) if os.path.exists(summary_path) else {}
    cycle = summary.get("control_cycle_us") or {}
    row = {
        "task": task, "surface": surface, "pulsation_mm": pulsation, "mode": mode,
        "contact": contact, "solver": summary.get("solver", ""),
        "completed": bool(summary.get("completed")) and status == 0, "exit_status": status,
        "rmse_path_m": number(summary.get("rmse_path_m")),
        "rmse_force_n": number(summary.get("rmse_force_n")),
        "max_force_n": number(summary.get("max_force_n")),
        "tracking_seconds": number(summary.get("tracking_seconds")),
        "mpc_rate_hz": number(summary.get("mpc_rate_hz")),
        "cycle_p50_us": number(cycle.get("p50")), "cycle_p99_us": number(cycle.get("p99")),
        "cycle_max_us": number(cycle.get("max")),
        "deadline_misses": summary.get("deadline_misses", ""),
        "faults": summary.get("faults", "no summary" if not summary else ""),
        "wall_seconds": round(wall, 2),
        "figure": os.path.relpath(os.path.join(run_dir, "plot.png"), out),
    }
    return row


def find(rows: list[dict], task: str, surface: str, mode: str) -> dict | None:
    for r in rows:
        if (r["task"], r["surface"], r["mode"]) == (task, surface, mode):
            return r
    return None


def checks(rows: list[dict], margin: float) -> list[dict]:
    """The qualitative ordering and the targets, each {name, passed, detail}; a comparison
    whose runs are missing or did not complete fails."""
    out = []
    factor = 1.0 + margin

    def beats(name: str, better: dict | None, worse: dict | None, key: str) -> None:
        if better is None or worse is None:
            return  # not in this grid (--tasks, --modes)
        b, w = better[key], worse[key]
        ok = better["completed"] and worse["completed"] and b <= factor * w
        out.append({"name": name, "passed": bool(ok),
                    "detail": f"{b:.4g} vs {w:.4g} (allowed {factor:.2f} x)"})

    for surface, _ in SURFACES:
        for task in TASKS:
            offline = find(rows, task, surface, "offline")
            fc = find(rows, task, surface, "offline_fc")
            mpc = find(rows, task, surface, "mpc_fc")
            beats(f"{task} {surface}: offline_fc force < offline", fc, offline, "rmse_force_n")
            if surface == "pulsing":
                beats(f"{task} {surface}: mpc_fc path < offline_fc", mpc, fc, "rmse_path_m")
                beats(f"{task} {surface}: mpc_fc force < offline_fc", mpc, fc, "rmse_force_n")
            if mpc is not None:
                path_max, force_max = TARGETS[surface]
                ok = (mpc["completed"] and mpc["rmse_path_m"] <= path_max and
                      mpc["rmse_force_n"] <= force_max)
                out.append({"name": f"{task} {surface}: mpc_fc target", "passed": bool(ok),
                            "detail": f"path {1e3 * mpc['rmse_path_m']:.3g} mm <= "
                                      f"{1e3 * path_max:g}, force {mpc['rmse_force_n']:.3g} N "
                                      f"<= {force_max:g}"})
    for r in rows:
        out.append({"name": f"{r['task']} {r['surface']} {r['mode']}: completed",
                    "passed": bool(r["completed"]),
                    "detail": f"exit {r['exit_status']}, faults \"{r['faults']}\""})
    return out


def cell(value, digits: int = 3) -> str:
    """A number to `digits` significant digits; NaN, None (JSON's null) and the rest: "-"."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        return "-"
    return f"{value:.{digits}g}"


def tables_markdown(rows: list[dict], level: int = 2) -> list[str]:
    """A table per surface in the paper's layout, the paper's values in parentheses."""
    tasks = [t for t in TASKS if any(r["task"] == t for r in rows)]
    modes = [m for m in MODES if any(r["mode"] == m for r in rows)]
    lines = []
    for surface, pulsation in SURFACES:
        if not any(r["surface"] == surface for r in rows):
            continue
        table = "III" if surface == "static" else "II"
        lines += ["#" * level + f" {surface.capitalize()} surface"
                  + (f" (pulsation {pulsation:g} mm at 1 Hz)" if pulsation else "")
                  + f": RMSE, ours (paper's Table {table} on its robot)", ""]
        header = "| mode |" + "".join(f" {t} path (m) | {t} force (N) |" for t in tasks)
        lines += [header, "|---|" + "---:|---:|" * len(tasks)]
        for mode in modes:
            cells = []
            for task in tasks:
                r = find(rows, task, surface, mode)
                paper = PAPER[surface][mode][task]
                mark = "" if r is None or r["completed"] else " (fault)"
                path = cell(r["rmse_path_m"]) if r else "-"
                force = cell(r["rmse_force_n"]) if r else "-"
                cells += [f"{path}{mark} ({paper[0]:g})", f"{force}{mark} ({paper[1]:g})"]
            lines.append(f"| {MODE_LABEL[mode]} (`{mode}`) | " + " | ".join(cells) + " |")
        lines.append("")
    return lines


def checks_markdown(results: list[dict], level: int = 2) -> list[str]:
    """The ordering and target checks one by one, the completions in one line (and each fault)."""
    lines = ["#" * level + " Checks", ""]
    completion = [c for c in results if c["name"].endswith(": completed")]
    lines += [f"- {'pass' if c['passed'] else 'FAIL'}: {c['name']}: {c['detail']}"
              for c in results if c not in completion]
    faulted = [c for c in completion if not c["passed"]]
    lines.append(f"- {'FAIL' if faulted else 'pass'}: {len(completion) - len(faulted)} of "
                 f"{len(completion)} runs completed")
    lines += [f"  - FAIL: {c['name']}: {c['detail']}" for c in faulted]
    return lines + [""]


def markdown(rows: list[dict], results: list[dict], title: str) -> str:
    lines = [f"# {title}", "", *tables_markdown(rows), *checks_markdown(results)]
    lines += ["## Runs", "", "| run | completed | MPC [Hz] | cycle p99 [us] | wall [s] | "
              "figure |", "|---|---|---:|---:|---:|---|"]
    for r in rows:
        lines.append(f"| {r['task']} {r['surface']} {r['mode']} | "
                     f"{'yes' if r['completed'] else 'no: ' + str(r['faults'])} | "
                     f"{cell(r['mpc_rate_hz'])} | {cell(r['cycle_p99_us'])} | "
                     f"{r['wall_seconds']} | [plot]({r['figure']}) |")
    return "\n".join(lines) + "\n"


def csv_value(value):
    return "" if isinstance(value, float) and not math.isfinite(value) else value


def json_value(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: json_value(v) for k, v in value.items()}
    if isinstance(value, list):
        return [json_value(v) for v in value]
    return value


def parse_list(text: str, allowed: tuple) -> list[str]:
    items = [s for s in text.split(",") if s]
    bad = [s for s in items if s not in allowed]
    if bad or not items:
        raise argparse.ArgumentTypeError(f"one or more of {','.join(allowed)}")
    return items


def main() -> int:
    here = os.path.dirname(os.path.abspath(__file__))
    source = os.path.dirname(os.path.dirname(here))
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true",
                        help=f"{QUICK_SECONDS:g} s of each path in lockstep (CI)")
    parser.add_argument("--build-dir", default=os.path.join(source, "build", "release"),
                        help="where tools/demo was built (default build/release)")
    parser.add_argument("--demo", help="the demo executable (default BUILD_DIR/tools/demo; "
                        "installed: bin/demo)")
    parser.add_argument("--out", help="results (default build/experiments[-quick])")
    parser.add_argument("--check", action="store_true",
                        help="exit 1 unless every run completed and every check passed")
    parser.add_argument("--margin", type=float, default=0.0,
                        help="loose margin of the ordering checks (default 0)")
    parser.add_argument("--clock", choices=("realtime", "lockstep"),
                        help="default realtime, lockstep with --quick")
    parser.add_argument("--duration", type=float, help="[s] of tracking per run")
    parser.add_argument("--jobs", type=int,
                        help="lockstep runs side by side (default 2 in lockstep, else 1)")
    parser.add_argument("--tasks", type=lambda s: parse_list(s, TASKS), default=list(TASKS))
    parser.add_argument("--modes", type=lambda s: parse_list(s, MODES), default=list(MODES))
    parser.add_argument("--contact", choices=CONTACTS, default=CONTACTS[0],
                        help="the plant's contact law (kuka_sim --contact): hertz (default), "
                        "the planner's own law; mujoco, MuJoCo's soft contact")
    parser.add_argument("--solver", choices=SOLVERS,
                        help="the MPC's solver (demo --solver; default: the firmware's)")
    args = parser.parse_args()
    if args.duration is not None and not (args.duration > 0):
        parser.error("--duration must be > 0")
    if not (args.margin >= 0):
        parser.error("--margin must be >= 0")
    demo = args.demo or os.path.join(args.build_dir, "tools", "demo")
    installed = os.path.normpath(os.path.join(here, "..", "..", "..", "bin", "demo"))
    if args.demo is None and not os.access(demo, os.X_OK) and os.access(installed, os.X_OK):
        demo = installed  # share/softmpc/scripts/grid.py beside bin/demo
    if not os.access(demo, os.X_OK):
        print(f"grid: no demo at {demo} (build the release preset first)", file=sys.stderr)
        return 2
    clock = args.clock or ("lockstep" if args.quick else "realtime")
    jobs = args.jobs if args.jobs is not None else (2 if clock == "lockstep" else 1)
    if jobs < 1 or (jobs > 1 and clock == "realtime"):
        parser.error("--jobs: >= 1, and 1 for real-time runs")
    duration = args.duration if args.duration is not None else (
        QUICK_SECONDS if args.quick else None)
    out = args.out or os.path.join(
        source, "build", ("experiments-quick" if args.quick else "experiments") +
        ("" if args.contact == CONTACTS[0] else "-" + args.contact) +
        ("" if args.solver is None else "-" + args.solver))
    os.makedirs(out, exist_ok=True)

    start = time.monotonic()
    runs = [(t, s, p, m) for s, p in SURFACES for t in args.tasks for m in args.modes]
    rows = []
    with concurrent.futures.ThreadPoolExecutor(max_workers=jobs) as pool:
        pending = [pool.submit(run_one, demo, out, t, s, p, m, clock, duration, args.contact,
                               args.solver) for t, s, p, m in runs]
        for i, future in enumerate(concurrent.futures.as_completed(pending), 1):
            row = future.result()
            rows.append(row)
            print(f"[{i}/{len(runs)}] {row['task']} {row['surface']} {row['mode']}: "
                  f"{'completed' if row['completed'] else 'FAILED (' + str(row['faults']) + ')'}"
                  f" path {cell(1e3 * row['rmse_path_m'])} mm, "
                  f"force {cell(row['rmse_force_n'])} N, {row['wall_seconds']} s", flush=True)
    order = {run[:2] + run[3:]: i for i, run in enumerate(runs)}
    rows.sort(key=lambda r: order[(r["task"], r["surface"], r["mode"])])
    results = checks(rows, args.margin)
    wall = time.monotonic() - start
    kind = (f"quick ({duration:g} s per run, {clock})" if args.quick else
            f"{clock}" + (f", {duration:g} s per run" if duration else ", one period per path"))
    solver = f", solver {args.solver}" if args.solver else ""
    title = (f"Tracking grid: {kind}, {args.contact} contact{solver}, {len(rows)} runs in "
             f"{wall:.0f} s")
    with open(os.path.join(out, "grid.md"), "w") as f:
        f.write(markdown(rows, results, title))
    with open(os.path.join(out, "grid.csv"), "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=CSV_COLUMNS)
        writer.writeheader()
        for r in rows:
            writer.writerow({k: csv_value(r[k]) for k in CSV_COLUMNS})
    with open(os.path.join(out, "grid.json"), "w") as f:
        json.dump(json_value({"title": title, "quick": args.quick, "clock": clock,
                              "contact": args.contact, "solver": args.solver,
                              "duration_s": duration, "wall_seconds": round(wall, 1),
                              "margin": args.margin, "runs": rows, "checks": results}), f,
                  indent=2)
        f.write("\n")
    failed = [c for c in results if not c["passed"]]
    print(f"grid: {len(rows)} runs in {wall:.0f} s, {len(results) - len(failed)} of "
          f"{len(results)} checks passed; wrote {os.path.join(out, 'grid.md')}, grid.csv, "
          f"grid.json")
    for c in failed:
        print(f"  FAIL {c['name']}: {c['detail']}")
    return 1 if args.check and failed else 0


if __name__ == "__main__":
    sys.exit(main())
