#!/usr/bin/python3
"""The paper's evaluation re-run on this code, in one Markdown file with its figures.

Gathers, from an inputs directory laid out as tools/report/run_all.sh writes it,

  sysid/sysid.json, sysid/fit.png        the pad's identification (tools/sysid, plot_sysid.py)
  sysid/truth.json (optional)            the simulated pad's true E, mu, k_d, for the error
  grid/grid.json, grid/runs/*/plot.png   the tracking grid (tools/experiments/grid.py)
  benchmark/to_benchmark.json, .png      the solver comparison (to_benchmark [--mpc])
  timing/rt_jitter.json                  wake-up jitter of a SCHED_FIFO thread (rt_jitter)

into OUT/report.md, the paper's Tables II-III and Figs. 6-9 beside their re-runs here, with
OUT/figures/: the input figures copied, and grid_rmse.png drawn here from grid.json (RMSE per
path and mode, one panel per surface and measure). A missing input is said so in its section;
every figure the report names is in OUT/figures.

usage: /usr/bin/python3 report.py --inputs DIR --out DIR [--title TEXT]
exit status: 0 written, 1 no input at all, 2 bad arguments or unreadable input
"""
import argparse
import importlib.util
import json
import math
import os
import re
import shutil
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

TASKS = ("circle", "eight", "line")
MODES = ("offline", "offline_fc", "mpc_fc")
MODE_LABEL = {"offline": "without FC", "offline_fc": "with FC", "mpc_fc": "MPC + FC"}
SURFACES = ("static", "pulsing")
# The paper's identification (section VI-B) and solver timing (its Table I, Matlab, and the
# C++ MPC solve of section VI), for the comparison columns.
PAPER_SYSID = {"mu": 0.4512, "k_d": 13.1315, "r_squared": 0.9103}
PAPER_MPC_SOLVE_MS = 150.0
FIGURES = "figures"


def load_grid_module():
    """tools/experiments/grid.py, whose tables and checks the report shows (one layout)."""
    here = os.path.dirname(os.path.abspath(__file__))
    path = os.path.join(here, "..", "experiments", "grid.py")
    sys.dont_write_bytecode = True  # no __pycache__ beside it in the source tree
    spec = importlib.util.spec_from_file_location("grid", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def load_json(path: str) -> dict | None:
    """A JSON file, or None if absent; printf's bare nan/inf read as null."""
    if not os.path.exists(path):
        return None
    with open(path) as f:
        text = f.read()
    return json.loads(re.sub(r"(?<=[:\[,\s])-?(nan|inf)\b", "null", text))


def num(value, fmt: str = ".4g", scale: float = 1.0) -> str:
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        return "-"
    return format(value * scale, fmt)


class Report:
    def __init__(self, inputs: str, out: str):
        self.inputs = inputs
        self.out = out
        self.lines: list[str] = []
        self.figures: list[str] = []
        os.makedirs(os.path.join(out, FIGURES), exist_ok=True)

    def add(self, *lines: str) -> None:
        self.lines.extend(lines)

    def figure(self, source: str, name: str, caption: str) -> bool:
        """Copies an input figure into OUT/figures as `name` and names it; False if absent."""
        if not os.path.exists(source):
            return False
        shutil.copyfile(source, os.path.join(self.out, FIGURES, name))
        self.link(name, caption)
        return True

    def link(self, name: str, caption: str) -> None:
        self.figures.append(name)
        self.add(f"![{caption}]({FIGURES}/{name})", "", f"*{caption}*", "")


def sysid_section(r: Report) -> bool:
    r.add("## System identification of the pad (paper section VI-B, Fig. 6)", "")
    fit = load_json(os.path.join(r.inputs, "sysid", "sysid.json"))
    if fit is None:
        r.add("Not run (no sysid/sysid.json).", "")
        return False
    truth = load_json(os.path.join(r.inputs, "sysid", "truth.json")) or {}
    hertz = fit.get("hertz", {})
    friction = fit.get("friction", {})

    def error(value, key):
        t = truth.get(key)
        if not isinstance(value, (int, float)) or not isinstance(t, (int, float)) or t == 0:
            return "-"
        return f"{100.0 * (value - t) / t:+.2f} %"

    r.add("Fitted on the logs of the firmware's `probe` task (cyclic indentation) and `slide` "
          "task (lines under a varying normal force) against the simulator's static pad; "
          "95 % intervals; the error is against the simulated pad's truth.", "",
          "| parameter | identified | 95 % | truth | error | R^2 | samples | paper |",
          "|---|---:|---:|---:|---:|---:|---:|---:|")
    e = hertz.get("young_modulus_pa")
    r.add(f"| E [kPa] | {num(e, '.5g', 1e-3)} | {num(hertz.get('young_modulus_ci95'), '.3g', 1e-3)}"
          f" | {num(truth.get('young_modulus_pa'), '.5g', 1e-3)} | "
          f"{error(e, 'young_modulus_pa')} | {num(hertz.get('r_squared'), '.4f')} | "
          f"{hertz.get('samples', '-')} | - |")
    for key, label, unit in (("mu", "mu", "-"), ("k_d", "k_d", "N s/m")):
        v = friction.get(key)
        r.add(f"| {label} [{unit}] | {num(v, '.5g')} | {num(friction.get(key + '_ci95'), '.3g')} |"
              f" {num(truth.get(key), '.5g')} | {error(v, key)} | "
              f"{num(friction.get('r_squared'), '.4f')} | {friction.get('samples', '-')} | "
              f"{PAPER_SYSID[key]:g} |")
    r.add("", f"The paper's friction fit had R^2 = {PAPER_SYSID['r_squared']:g}.", "")
    r.figure(os.path.join(r.inputs, "sysid", "fit.png"), "sysid_fit.png",
             "Fig. 6 re-run: the Hertz fit of the indentation and the friction-law fit of the "
             "sliding data")
    return True


def grid_figure(r: Report, grid: dict) -> None:
    """RMSE per path and mode: path and force, static and pulsing (log scale)."""
    runs = grid.get("runs", [])
    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    width = 0.8 / len(MODES)
    for row, (key, label, scale) in enumerate((("rmse_path_m", "path RMSE [mm]", 1e3),
                                                ("rmse_force_n", "force RMSE [N]", 1.0))):
        for col, surface in enumerate(SURFACES):
            ax = axes[row][col]
            for k, mode in enumerate(MODES):
                values = []
                for task in TASKS:
                    run = next((x for x in runs if (x["task"], x["surface"], x["mode"]) ==
                                (task, surface, mode)), None)
                    v = run.get(key) if run else None
                    values.append(v * scale if isinstance(v, (int, float)) else float("nan"))
                ax.bar([i + (k - 1) * width for i in range(len(TASKS))], values, width,
                       label=MODE_LABEL[mode])
            ax.set_xticks(range(len(TASKS)), TASKS)
            ax.set_yscale("log")
            ax.set_ylabel(label)
            ax.set_title(f"{surface} surface")
            ax.grid(True, axis="y", which="both", alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.suptitle(grid.get("title", "tracking grid"))
    fig.tight_layout()
    name = "grid_rmse.png"
    fig.savefig(os.path.join(r.out, FIGURES, name), dpi=110)
    plt.close(fig)
    r.link(name, "Tracking RMSE of the grid, per path and mode (log scale)")


def grid_section(r: Report) -> bool:
    r.add("## Tracking grid (paper Tables II-III, Figs. 8-9)", "")
    grid_dir = os.path.join(r.inputs, "grid")
    grid = load_json(os.path.join(grid_dir, "grid.json"))
    if grid is None:
        r.add("Not run (no grid/grid.json).", "")
        return False
    r.add(f"{grid.get('title', '')}. Ours against the paper's values (in parentheses) on its "
          "robot; ours are the simulator's ground truth.", "")
    layout = load_grid_module()
    r.add(*layout.tables_markdown(grid.get("runs", []), level=3))
    r.add(*layout.checks_markdown(grid.get("checks", []), level=3))
    grid_figure(r, grid)
    shown = 0
    for run in grid.get("runs", []):
        source = os.path.join(grid_dir, run.get("figure", ""))
        name = f"run_{run['task']}_{run['surface']}_{run['mode']}.png"
        caption = (f"{run['task']}, {run['surface']} surface, {run['mode']}: path and force "
                   "against their references (true, measured, the plan's prediction)")
        shown += r.figure(source, name, caption) if run.get("figure") else 0
    missing = len(grid.get("runs", [])) - shown
    if missing:
        r.add(f"The per-run figures of the other {missing} runs stay with the grid's output "
              "(`runs/<path>-<surface>-<mode>/plot.png`).", "")
    return True


def benchmark_section(r: Report) -> bool:
    r.add("## Solver comparison (paper Table I, Fig. 7)", "")
    bench = load_json(os.path.join(r.inputs, "benchmark", "to_benchmark.json"))
    if bench is None:
        r.add("Not run (no benchmark/to_benchmark.json).", "")
        return False
    r.add("The six methods on the same problem (circle, 3 N, N = 50, dt = 0.02 s) from the same "
          "guess. Time to an ADMM residual of 1e-2 (the paper's stop; the ADMM's primal residual "
          "measures the blocks' agreement and is small at once) and to feasibility (the largest "
          "constraint violation of the method's own dynamic trajectory below 1e-2, one measure "
          "for every method).", "",
          "| method | converged | time [s] | to residual 1e-2 [s] | to feasible [s] | "
          "DDP iterations | final cost | final residual |",
          "|---|---|---:|---:|---:|---:|---:|---:|")
    for m in bench.get("methods", []):
        r.add(f"| {m.get('name')} | {'yes' if m.get('converged') else 'no'} | "
              f"{num(m.get('time_s'), '.3g')} | {num(m.get('time_to_residual_s'), '.3g')} | "
              f"{num(m.get('time_to_feasible_s'), '.3g')} | {m.get('ddp_iterations', '-')} | "
              f"{num(m.get('final_cost'), '.4g')} | {num(m.get('final_residual'), '.3g')} |")
    r.add("")
    mpc = bench.get("mpc")
    if mpc:
        r.add(f"Receding-horizon MPC ({mpc.get('solves', '-')} warm-started solves along the "
              f"circle): median {num(mpc.get('median_ms'), '.3g')} ms, p99 "
              f"{num(mpc.get('p99_ms'), '.3g')} ms, max {num(mpc.get('max_ms'), '.3g')} ms, "
              f"{mpc.get('failures', '-')} failures (the paper: {PAPER_MPC_SOLVE_MS:g} ms per "
              "solve).", "")
    r.figure(os.path.join(r.inputs, "benchmark", "to_benchmark.png"), "to_benchmark.png",
             "Fig. 7 re-run: normalised cost and constraint residual against DDP iterations")
    return True


def timing_section(r: Report) -> bool:
    r.add("## Timing", "")
    any_input = False
    grid = load_json(os.path.join(r.inputs, "grid", "grid.json"))
    runs = [x for x in (grid or {}).get("runs", []) if x.get("mode") == "mpc_fc"]
    if runs:
        any_input = True
        r.add(f"Control cycle (receive to send) and MPC rate in the grid's `mpc_fc` runs "
              f"({(grid or {}).get('clock', '-')} clock):", "",
              "| run | MPC [Hz] | cycle p50 [us] | p99 [us] | max [us] | deadline misses |",
              "|---|---:|---:|---:|---:|---:|")
        for x in runs:
            r.add(f"| {x['task']} {x['surface']} | {num(x.get('mpc_rate_hz'), '.4g')} | "
                  f"{num(x.get('cycle_p50_us'), '.3g')} | {num(x.get('cycle_p99_us'), '.3g')} | "
                  f"{num(x.get('cycle_max_us'), '.3g')} | {x.get('deadline_misses', '-')} |")
        r.add("")
    jitter = load_json(os.path.join(r.inputs, "timing", "rt_jitter.json"))
    if jitter:
        any_input = True
        r.add(f"Wake-up latency of a SCHED_FIFO thread at a {num(jitter.get('period_us'), 'g')} us"
              f" period for {num(jitter.get('duration_s'), 'g')} s (rt_jitter):", "",
              "| measured by | min [us] | avg [us] | p99 [us] | p99.9 [us] | max [us] | misses |",
              "|---|---:|---:|---:|---:|---:|---:|")
        for key in ("ours", "cyclictest"):
            j = jitter.get(key)
            if isinstance(j, dict):
                r.add(f"| {key} | {num(j.get('min_us'), '.3g')} | {num(j.get('avg_us'), '.3g')} |"
                      f" {num(j.get('p99_us'), '.3g')} | {num(j.get('p999_us'), '.3g')} | "
                      f"{num(j.get('max_us'), '.4g')} | {j.get('misses', '-')} |")
        r.add("")
    if not any_input:
        r.add("Not run (no grid/grid.json, no timing/rt_jitter.json).", "")
    return any_input


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--inputs", required=True, help="run_all.sh's output directory")
    parser.add_argument("--out", required=True, help="where report.md and figures/ go")
    parser.add_argument("--title", default="The paper's evaluation, re-run on this code")
    args = parser.parse_args()
    if not os.path.isdir(args.inputs):
        print(f"report: no directory {args.inputs}", file=sys.stderr)
        return 2
    r = Report(args.inputs, args.out)
    r.add(f"# {args.title}", "")
    meta = load_json(os.path.join(args.inputs, "run.json")) or {}
    if meta:
        r.add(f"Run {meta.get('date', '-')} on {meta.get('machine', '-')}, commit "
              f"`{meta.get('commit', '-')}`, {meta.get('variant', '-')} variant.", "")
    try:
        found = [sysid_section(r), grid_section(r), benchmark_section(r), timing_section(r)]
    except (OSError, ValueError, KeyError) as e:
        print(f"report: {e}", file=sys.stderr)
        return 2
    path = os.path.join(args.out, "report.md")
    with open(path, "w") as f:
        f.write("\n".join(r.lines).rstrip() + "\n")
    print(f"report: wrote {path} with {len(r.figures)} figures")
    return 0 if any(found) else 1


if __name__ == "__main__":
    sys.exit(main())
