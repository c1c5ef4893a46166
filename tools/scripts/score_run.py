#!/usr/bin/python3
"""Scores a closed-loop run on the simulator's ground truth and plots it (the paper's Figs. 8-9).

Inputs: kuka_sim's --truth CSV (per period: the true normal force, the true contact point =
tip centre - R n, ...) and the firmware's --log CSV (per control cycle: state, the measured and
desired normal force, the measured tip and the reference point tip_ref). Both carry the robot
time t [s] (the firmware's is the FRI timestamp, which is the simulator's time); each firmware
row is joined to the truth row nearest in t, within --max-skew (0.5 ms).

Scores (over the tracking phase: firmware state == track):
  rmse_path_m   RMS of the in-plane distance (perpendicular to the surface normal) between the
                true contact point and the firmware's reference point tip_ref of the same time
  rmse_force_n  RMS of the true normal force - the firmware's desired force
  max_force_n   the largest true normal force over the whole truth log
  tracking_seconds  robot time spent tracking
Writes OUT_DIR/score.json and OUT_DIR/plot.png and prints a table beside the firmware's own
estimates. With --json PATH: the firmware's summary (--firmware-json) with rmse_path_m,
rmse_force_n and max_force_n replaced by the ground truth's, the firmware's own values kept as
firmware_rmse_path_m, firmware_rmse_force_n and firmware_max_force_n, and tracking_seconds,
matched_samples and score_source added. Debian's python3-numpy and python3-matplotlib.

usage: /usr/bin/python3 score_run.py --truth TRUTH.csv --firmware FIRMWARE.csv --out-dir DIR
           [--firmware-json FIRMWARE.json] [--sim-json SIM.json] [--json MERGED.json]
           [--normal X,Y,Z] [--max-skew S] [--title TEXT]
exit status: 0 scored, 1 no tracking phase or nothing joined, 2 bad arguments or unreadable input
"""
import argparse
import csv
import json
import math
import os
import re
import sys

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

TRACK_STATE = "track"
MM_PER_M = 1e3


def read_csv(path: str, numeric: list[str], text: list[str] = (),
             optional: list[str] = ()) -> dict[str, np.ndarray]:
    """The named columns of a CSV with a header: numeric ones as float arrays, text as lists;
    the optional numeric ones only where the header has them."""
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header is None:
            raise ValueError(f"{path}: empty")
        numeric = [*numeric, *(name for name in optional if name in header)]
        columns: dict[str, list] = {name: [] for name in [*numeric, *text]}
        missing = [name for name in columns if name not in header]
        if missing:
            raise ValueError(f"{path}: no column {', '.join(missing)}")
        index = {name: header.index(name) for name in columns}
        for row in reader:
            if len(row) != len(header):
                continue  # a row cut short (the writer was killed): skip it
            for name in numeric:
                columns[name].append(float(row[index[name]]))
            for name in text:
                columns[name].append(row[index[name]])
    out: dict[str, np.ndarray] = {name: np.asarray(columns[name], dtype=float) for name in numeric}
    for name in text:
        out[name] = np.asarray(columns[name], dtype=object)
    return out


def join_nearest(t_from: np.ndarray, t_to: np.ndarray, max_skew: float) -> np.ndarray:
    """For each time in t_from, the index of the nearest time in t_to (sorted), or -1 if it is
    farther than max_skew."""
    if t_to.size == 0:
        return np.full(t_from.shape, -1, dtype=int)
    right = np.clip(np.searchsorted(t_to, t_from), 0, t_to.size - 1)
    left = np.clip(right - 1, 0, t_to.size - 1)
    pick = np.where(np.abs(t_to[left] - t_from) <= np.abs(t_to[right] - t_from), left, right)
    return np.where(np.abs(t_to[pick] - t_from) <= max_skew, pick, -1)


def in_plane(d: np.ndarray, n: np.ndarray) -> np.ndarray:
    """The components of the rows of d perpendicular to the unit normal n."""
    return d - np.outer(d @ n, n)


def rms(x: np.ndarray) -> float:
    return float(math.sqrt(np.mean(np.square(x)))) if x.size else float("nan")


def score(truth: dict, fw: dict, n: np.ndarray, max_skew: float) -> tuple[dict, dict]:
    """The scores and the joined arrays of the tracking phase (for the plot)."""
    order = np.argsort(truth["t"], kind="stable")
    truth = {k: v[order] for k, v in truth.items()}
    match = join_nearest(fw["t"], truth["t"], max_skew)
    tracking = (fw["state"] == TRACK_STATE) & (match >= 0)
    track_rows = int(np.count_nonzero(fw["state"] == TRACK_STATE))
    idx = match[tracking]
    contact = np.column_stack([truth[f"contact_{a}"][idx] for a in "xyz"])
    tip_ref = np.column_stack([fw[f"tip_ref_{a}"][tracking] for a in "xyz"])
    path_error = np.linalg.norm(in_plane(contact - tip_ref, n), axis=1)
    force_error = truth["normal_force"][idx] - fw["force_desired"][tracking]
    t_track = fw["t"][tracking]
    period = float(np.median(np.diff(fw["t"]))) if fw["t"].size > 1 else 0.0
    result = {
        "rmse_path_m": rms(path_error),
        "rmse_force_n": rms(force_error),
        "max_force_n": float(np.max(truth["normal_force"])) if truth["t"].size else float("nan"),
        "tracking_seconds": float(t_track[-1] - t_track[0] + period) if t_track.size else 0.0,
        "max_path_error_m": float(np.max(path_error)) if path_error.size else float("nan"),
        "max_force_error_n": float(np.max(np.abs(force_error))) if force_error.size else float(
            "nan"),
        "matched_samples": int(idx.size),
        "tracking_samples": track_rows,
        "firmware_rows": int(fw["t"].size),
        "unmatched_rows": int(np.count_nonzero(match < 0)),
    }
    joined = {"t": t_track, "contact": contact, "tip_ref": tip_ref, "truth": truth, "match": match}
    return result, joined


def plot(path: str, fw: dict, joined: dict, n: np.ndarray, title: str) -> None:
    """The paper's Figs. 8-9 layout. Top: the path in the surface plane (reference vs the true
    contact point) over the tracking phase, and its two in-plane coordinates against time;
    bottom: the normal and the frictional force against time, true (simulator), measured (F/T)
    and predicted by the model (the plan's force state, firmware log force_plan_*), with the
    desired normal force."""
    truth = joined["truth"]
    # In-plane axes: e1 = world x (or y if x is along n) projected onto the plane, e2 = n x e1.
    e1 = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = e1 - (e1 @ n) * n
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    fig, ((ax_path, ax_coord), (ax_force, ax_friction)) = plt.subplots(
        2, 2, figsize=(14, 9), height_ratios=[1.2, 1])
    if joined["t"].size:
        ref = joined["tip_ref"]
        true = joined["contact"]
        origin = ref.mean(axis=0)
        ax_path.plot(MM_PER_M * (ref - origin) @ e1, MM_PER_M * (ref - origin) @ e2, "k--",
                     linewidth=1.2, label="reference (firmware tip_ref)")
        ax_path.plot(MM_PER_M * (true - origin) @ e1, MM_PER_M * (true - origin) @ e2,
                     color="tab:red", linewidth=1.0, label="true contact point (simulator)")
        ax_path.set_aspect("equal", adjustable="datalim")
        ts = joined["t"] - joined["t"][0]
        for axis, name, colour in ((e1, "e1", "tab:red"), (e2, "e2", "tab:purple")):
            ax_coord.plot(ts, MM_PER_M * (ref - origin) @ axis, "k--", linewidth=1.0)
            ax_coord.plot(ts, MM_PER_M * (true - origin) @ axis, color=colour, linewidth=1.0,
                          label=f"{name}: true (reference dashed)")
        ax_coord.legend(fontsize=8, loc="best")
    ax_path.set_xlabel("in-plane e1 [mm] (about the reference's mean)")
    ax_path.set_ylabel("in-plane e2 [mm]")
    ax_path.set_title("path in the surface plane, tracking phase")
    ax_coord.set_xlabel("tracking time [s]")
    ax_coord.set_ylabel("in-plane position [mm]")
    ax_coord.set_title("tracked vs commanded, against time")
    for ax in (ax_path, ax_coord):
        ax.grid(True, alpha=0.3)
    if joined["t"].size:
        ax_path.legend(fontsize=8, loc="best")
    else:
        ax_path.text(0.5, 0.5, "no tracking phase", transform=ax_path.transAxes, ha="center")

    t0 = fw["t"][0] if fw["t"].size else 0.0
    match = joined["match"]
    ok = match >= 0
    t_truth = truth["t"][match[ok]] - t0
    ax_force.plot(t_truth, truth["normal_force"][match[ok]], color="tab:red", linewidth=1.0,
                  label="true (simulator)")
    ax_force.plot(fw["t"] - t0, fw["normal_force"], color="tab:blue", linewidth=0.8, alpha=0.7,
                  label="measured (firmware, F/T)")
    ax_force.plot(fw["t"] - t0, fw["force_desired"], "k--", linewidth=1.2, label="desired")
    if "tangential_force" in truth:
        ax_friction.plot(t_truth, truth["tangential_force"][match[ok]], color="tab:red",
                         linewidth=1.0, label="true (simulator)")
    if all(f"force_{a}" in fw for a in "xyz"):
        measured = np.column_stack([fw[f"force_{a}"] for a in "xyz"])
        ax_friction.plot(fw["t"] - t0, np.linalg.norm(in_plane(measured, n), axis=1),
                         color="tab:blue", linewidth=0.8, alpha=0.7,
                         label="measured (firmware, F/T)")
    if all(f"force_plan_{a}" in fw for a in "xyz"):
        planned = np.column_stack([fw[f"force_plan_{a}"] for a in "xyz"])
        ax_force.plot(fw["t"] - t0, planned @ n, color="tab:green", linewidth=1.0,
                      label="predicted (the plan's model)")
        ax_friction.plot(fw["t"] - t0, np.linalg.norm(in_plane(planned, n), axis=1),
                         color="tab:green", linewidth=1.0, label="predicted (the plan's model)")
    tracking = fw["state"] == TRACK_STATE
    for ax in (ax_force, ax_friction):
        if np.any(tracking):
            ts = fw["t"][tracking] - t0
            ax.axvspan(ts[0], ts[-1], color="tab:green", alpha=0.08, label="tracking")
        ax.set_xlabel("robot time since the firmware's first message [s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    ax_force.set_ylabel("normal force [N]")
    ax_friction.set_ylabel("frictional (tangential) force [N]")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def fmt(value, scale: float = 1.0, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value * scale:.{digits}f}"


def print_table(result: dict, summary: dict, sim: dict) -> None:
    rows = [
        ("path RMSE [mm]", fmt(result["rmse_path_m"], MM_PER_M),
         fmt(summary.get("rmse_path_m"), MM_PER_M)),
        ("force RMSE [N]", fmt(result["rmse_force_n"]), fmt(summary.get("rmse_force_n"))),
        ("max normal force [N]", fmt(result["max_force_n"]), fmt(summary.get("max_force_n"))),
        ("max path error [mm]", fmt(result["max_path_error_m"], MM_PER_M), "-"),
        ("max |force error| [N]", fmt(result["max_force_error_n"]), "-"),
        ("tracking [s]", fmt(result["tracking_seconds"], digits=2), "-"),
    ]
    width = max(len(r[0]) for r in rows)
    print(f"{'':{width}}  {'ground truth':>12}  {'firmware':>10}")
    for name, truth, own in rows:
        print(f"{name:{width}}  {truth:>12}  {own:>10}")
    if summary:
        cycle = summary.get("control_cycle_us", {})
        us = "/".join(fmt(cycle.get(k), digits=1) for k in ("p50", "p99", "max"))
        print(f"completed={'yes' if summary.get('completed') else 'no'} "
              f"final_state={summary.get('final_state', '-')} "
              f"faults=\"{summary.get('faults', '')}\" "
              f"solver={summary.get('solver', '-')} "
              f"mpc={fmt(summary.get('mpc_rate_hz'), digits=1)} Hz "
              f"cycle p50/p99/max={us} us "
              f"deadline_misses={summary.get('deadline_misses', '-')}")
        wait = summary.get("receive_wait_us")
        if wait and wait.get("samples"):
            waits = "/".join(fmt(wait.get(k), digits=1) for k in ("p50", "p99", "max"))
            # In lockstep the simulator waits while a plan is solved inline, so the messages
            # queued meanwhile measure the solves, not a latency a robot would see.
            lockstep = bool(sim) and sim.get("clock") == "lockstep"
            print(f"monitoring message queued before the control thread took it: "
                  f"p50/p99/max={waits} us, {wait.get('over_period', '-')} of "
                  f"{wait.get('samples')} a period or more"
                  + (" (lockstep: the inline solves, not a latency)" if lockstep else ""))
    if sim:
        print(f"simulator: {fmt(sim.get('sim_seconds'), digits=2)} s simulated, "
              f"real-time factor {fmt(sim.get('real_time_factor'), digits=3)}, "
              f"skipped periods {sim.get('skipped_periods', '-')}")
    print(f"joined {result['matched_samples']} of {result['tracking_samples']} tracking rows "
          f"({result['unmatched_rows']} firmware rows without a truth row)")


def load_json(path: str | None) -> dict:
    """A summary written by printf: a non-finite number ("nan", "-nan", "inf") reads as None."""
    if not path:
        return {}
    with open(path) as f:
        text = f.read()
    text = re.sub(r"(?<=[:\[,\s])-?(nan|inf)\b", "null", text)
    return json.loads(text)


def finite_or_none(value):
    """JSON has no NaN: non-finite floats are written as null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: finite_or_none(v) for k, v in value.items()}
    if isinstance(value, list):
        return [finite_or_none(v) for v in value]
    return value


def parse_normal(text: str) -> np.ndarray:
    values = [float(v) for v in text.split(",")]
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError("--normal: three comma-separated numbers")
    n = np.asarray(values)
    if np.linalg.norm(n) == 0:
        raise argparse.ArgumentTypeError("--normal: zero vector")
    return n / np.linalg.norm(n)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--truth", required=True, help="kuka_sim --truth CSV")
    parser.add_argument("--firmware", required=True, help="firmware --log CSV")
    parser.add_argument("--out-dir", required=True, help="where score.json and plot.png go")
    parser.add_argument("--firmware-json",
                        help="firmware --json summary (the table's right column)")
    parser.add_argument("--sim-json", help="kuka_sim --json summary")
    parser.add_argument("--json", help="the firmware summary with the ground-truth scores")
    parser.add_argument("--normal", type=parse_normal, default=np.array([0.0, 0.0, 1.0]),
                        help="surface normal (default 0,0,1)")
    parser.add_argument("--max-skew", type=float, default=0.5e-3,
                        help="[s] largest time difference of joined rows (default 0.0005)")
    parser.add_argument("--title", default="closed loop against kuka_sim")
    args = parser.parse_args()
    try:
        truth = read_csv(args.truth, ["t", "normal_force", "contact_x", "contact_y", "contact_z"],
                         optional=["tangential_force"])
        fw = read_csv(args.firmware,
                      ["t", "normal_force", "force_desired", "tip_ref_x", "tip_ref_y", "tip_ref_z"],
                      ["state"],
                      optional=[f"force_{a}" for a in "xyz"] + [f"force_plan_{a}" for a in "xyz"])
        summary = load_json(args.firmware_json)
        sim = load_json(args.sim_json)
    except (OSError, ValueError) as e:
        print(f"score_run: {e}", file=sys.stderr)
        return 2

    result, joined = score(truth, fw, args.normal, args.max_skew)
    os.makedirs(args.out_dir, exist_ok=True)
    with open(os.path.join(args.out_dir, "score.json"), "w") as f:
        json.dump(finite_or_none(result), f, indent=2)
        f.write("\n")
    plot(os.path.join(args.out_dir, "plot.png"), fw, joined, args.normal, args.title)
    print_table(result, summary, sim)
    if args.json:
        merged = dict(summary)
        for key in ("rmse_path_m", "rmse_force_n", "max_force_n"):
            if key in summary:
                merged[f"firmware_{key}"] = summary[key]
            merged[key] = result[key]
        merged["tracking_seconds"] = result["tracking_seconds"]
        merged["matched_samples"] = result["matched_samples"]
        merged["score_source"] = "kuka_sim ground truth (tools/scripts/score_run.py)"
        with open(args.json, "w") as f:
            json.dump(finite_or_none(merged), f, indent=2)
            f.write("\n")
    print(f"wrote {os.path.join(args.out_dir, 'score.json')}, "
          f"{os.path.join(args.out_dir, 'plot.png')}" + (f", {args.json}" if args.json else ""))
    if result["matched_samples"] == 0:
        print("score_run: no tracking phase joined to the truth", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
