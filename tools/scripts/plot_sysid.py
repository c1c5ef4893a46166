#!/usr/bin/python3
"""The pad's identification figure (the paper's Fig. 6) from tools/sysid --plot-data DIR.

Inputs, either or both (each holds only the samples its fit used):
  DIR/indentation.csv  depth_m: the tip's travel below the fitted first-contact height (the
                       logged depth + the fitted offset d0), force_n: the measured normal force,
                       depth_fit_m: the fitted model's depth at the measured force, + d0. The
                       model is the Hertz law in its inverse form with the mount's series
                       compliance c, depth = (9 F^2 / (16 E*^2 R))^(1/3) + c F, and fitHertz
                       minimises the depth residuals; so the column is the model's depth for
                       each measured force, not a force for each measured depth.
  DIR/sliding.csv      normal_force_n, speed_m_s, friction_n (measured), friction_fit_n (the
                       fitted law mu F_n [1 + (2 nu - 1) 3 a^2 / (10 R^2)] + k_d v at the
                       sample), weight (the final Huber weight; < 1: down-weighted)
  --json               sysid --json: E, mu, k_d with their 95 % intervals, R^2 (without it the
                       legend has no intervals; R^2 is computed from the CSVs as sysid does,
                       and mu, k_d are read back from friction_fit_n, which is linear in F_n,
                       F_n^(5/3) and v)

Left: force against indentation, measured points (every k-th if many) and the fitted curve (and
with --json, dashed, the pad alone without the mount's c F). Middle: friction against normal
force, the points coloured by sliding speed, down-weighted ones open, the fitted law at three
speeds. Right: friction less the fitted law's mu term against speed, and the fitted k_d v.
Debian's python3-numpy and python3-matplotlib.

usage: /usr/bin/python3 plot_sysid.py --data DIR [--json sysid.json] --out FIG.png
           [--max-points N] [--title TEXT]
exit status: 0 drawn, 1 nothing to plot (no samples in DIR), 2 bad arguments or unreadable input
"""
import argparse
import csv
import json
import math
import os
import sys

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

INDENTATION = ["depth_m", "force_n", "depth_fit_m"]
SLIDING = ["normal_force_n", "speed_m_s", "friction_n", "friction_fit_n", "weight"]
MM_PER_M = 1e3
KPA_PER_PA = 1e-3
UM_PER_M = 1e6
SPEED_QUANTILES = (0.1, 0.5, 0.9)  # the speeds at which the friction law is drawn
COLOUR_QUANTILE = 0.99  # the speed colour scale ends here: a few stick-slip bursts run faster
LEGEND_ROOM = 1.3  # the y range is stretched by this so the legend sits above the data
CURVE_POINTS = 200


def read_csv(path: str, names: list[str]) -> dict[str, np.ndarray] | None:
    """The named columns of a CSV with a header as float arrays; None if there is no file."""
    if not os.path.exists(path):
        return None
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header is None:
            return {name: np.empty(0) for name in names}
        missing = [name for name in names if name not in header]
        if missing:
            raise ValueError(f"{path}: no column {', '.join(missing)}")
        index = [header.index(name) for name in names]
        rows = [[float(row[i]) for i in index] for row in reader if row]
    data = np.asarray(rows, dtype=float).reshape(-1, len(names))
    return {name: data[:, k] for k, name in enumerate(names)}


def load_json(path: str | None) -> dict:
    if not path:
        return {}
    with open(path) as f:
        return json.load(f)


def every_kth(n: int, max_points: int) -> np.ndarray:
    """Indices of every k-th sample, k the smallest that shows at most max_points."""
    return np.arange(0, n, max(1, math.ceil(n / max_points)))


def r_squared(y: np.ndarray, fit: np.ndarray) -> float:
    sst = float(np.sum(np.square(y - y.mean())))
    return 1.0 - float(np.sum(np.square(y - fit))) / sst if sst > 0 else 0.0


def friction_terms(s: dict) -> tuple[float, float]:
    """(mu, k_d) read back from the fitted values: the law is mu F_n + mu beta F_n^(5/3) + k_d v
    (the contact-size factor's a^2 grows as F_n^(2/3)), so least squares reproduces them."""
    fn = s["normal_force_n"]
    x = np.column_stack([fn, fn ** (5.0 / 3.0), s["speed_m_s"]])
    coef, *_ = np.linalg.lstsq(x, s["friction_fit_n"], rcond=None)
    return float(coef[0]), float(coef[2])


def plot_indentation(ax, d: dict, hertz: dict, max_points: int) -> None:
    n = d["force_n"].size
    shown = every_kth(n, max_points)
    ax.plot(MM_PER_M * d["depth_m"][shown], d["force_n"][shown], ".", color="tab:blue",
            markersize=2.5, alpha=0.5,
            label=f"measured ({n} samples" + (f", {shown.size} shown)" if shown.size < n else ")"))
    order = np.argsort(d["force_n"], kind="stable")
    force = np.linspace(d["force_n"][order[0]], d["force_n"][order[-1]], CURVE_POINTS)
    depth = np.interp(force, d["force_n"][order], d["depth_fit_m"][order])
    r2 = hertz.get("r_squared", r_squared(d["depth_m"], d["depth_fit_m"]))
    if "young_modulus_pa" in hertz:
        fit = (f"Hertz fit: E = {KPA_PER_PA * hertz['young_modulus_pa']:.2f} "
               f"± {KPA_PER_PA * hertz['young_modulus_ci95']:.2f} kPa, $R^2$ = {r2:.4f}\n"
               f"d0 = {MM_PER_M * hertz['offset_m']:.3f} mm, "
               f"c = {UM_PER_M * hertz['compliance_m_per_n']:.1f} µm/N (95 %)")
    else:
        fit = f"Hertz fit, $R^2$ = {r2:.4f}"
    ax.plot(MM_PER_M * depth, force, color="tab:red", linewidth=2.0, label=fit)
    if "compliance_m_per_n" in hertz:
        ax.plot(MM_PER_M * (depth - hertz["compliance_m_per_n"] * force), force, "--",
                color="tab:red", linewidth=1.0, label="the pad alone (less the mount's c F)")
    ax.set_xlabel("tip travel below the fitted first contact (pad + mount) [mm]")
    ax.set_ylabel("normal force [N]")
    ax.set_title("indentation (probe task)")
    ax.set_xlim(left=0.0)
    ax.set_ylim(bottom=0.0)
    ax.legend(fontsize=8, loc="upper left")


def plot_sliding(ax_fn, ax_v, fig, s: dict, friction: dict, max_points: int) -> None:
    n = s["friction_n"].size
    shown = every_kth(n, max_points)
    down = s["weight"] < 1.0
    mu, k_d = friction_terms(s)
    mu = friction.get("mu", mu)
    k_d = friction.get("k_d", k_d)
    r2 = friction.get("r_squared", r_squared(s["friction_n"], s["friction_fit_n"]))
    speed_mm = MM_PER_M * s["speed_m_s"]
    norm = plt.Normalize(speed_mm.min(), float(np.quantile(speed_mm, COLOUR_QUANTILE)))
    cmap = plt.get_cmap("viridis")
    full, part = shown[~down[shown]], shown[down[shown]]
    count = f"{n} samples" + (f", {shown.size} shown" if shown.size < n else "")
    points = ax_fn.scatter(s["normal_force_n"][full], s["friction_n"][full], c=speed_mm[full],
                           cmap=cmap, norm=norm, s=5, alpha=0.7, linewidths=0,
                           label=f"measured ({count})")
    ax_fn.scatter(s["normal_force_n"][part], s["friction_n"][part], s=14, facecolors="none",
                  edgecolors=cmap(norm(speed_mm[part])), linewidths=0.7,
                  label=f"down-weighted, Huber weight < 1 ({int(np.count_nonzero(down))})")
    fig.colorbar(points, ax=ax_fn, label="sliding speed [mm/s]", pad=0.01, extend="max")
    # The law at a speed v: each sample's fitted value moved along k_d from its own speed.
    coulomb = s["friction_fit_n"] - k_d * s["speed_m_s"]
    order = np.argsort(s["normal_force_n"], kind="stable")
    fn = np.linspace(s["normal_force_n"][order[0]], s["normal_force_n"][order[-1]], CURVE_POINTS)
    at_zero = np.interp(fn, s["normal_force_n"][order], coulomb[order])
    if "mu_ci95" in friction:
        law = (f"fitted law: μ = {mu:.4f} ± {friction['mu_ci95']:.4f},\n"
               f"$k_d$ = {k_d:.2f} ± {friction['k_d_ci95']:.2f} N s/m (95 %)")
    else:
        law = f"fitted law: μ = {mu:.4f},\n$k_d$ = {k_d:.2f} N s/m"
    quantiles = "/".join(f"{100 * q:.0f}" for q in SPEED_QUANTILES)
    for k, q in enumerate(SPEED_QUANTILES):
        v = float(np.quantile(s["speed_m_s"], q))
        label = f"{law}, $R^2$ = {r2:.4f},\nat the {quantiles} % speeds" if k == 0 else None
        ax_fn.plot(fn, at_zero + k_d * v, color=cmap(norm(MM_PER_M * v)), linewidth=2.0,
                   label=label)
        ax_fn.annotate(f"{MM_PER_M * v:.0f} mm/s", (fn[-1], at_zero[-1] + k_d * v),
                       xytext=(3, 0), textcoords="offset points", fontsize=7, va="center")
    ax_fn.legend(fontsize=8, loc="upper left", framealpha=0.9)
    ax_fn.set_xlabel("normal force [N]")
    ax_fn.set_ylabel("friction force [N]")
    ax_fn.set_title("sliding (slide task): friction against normal force")
    ax_fn.margins(x=0.14)  # room for the speed labels at the lines' right ends
    bottom, top = ax_fn.get_ylim()
    ax_fn.set_ylim(bottom, bottom + LEGEND_ROOM * (top - bottom))

    # Partial residuals: the measured friction less the fitted mu term, against the k_d v line.
    viscous = s["friction_n"] - coulomb
    ax_v.plot(speed_mm[part], viscous[part], "o", markersize=3.5, markerfacecolor="none",
              markeredgecolor="tab:orange", markeredgewidth=0.6, alpha=0.6,
              label="down-weighted")
    ax_v.plot(speed_mm[full], viscous[full], ".", color="tab:blue", markersize=2.5, alpha=0.6,
              label=f"measured ({count})")
    v = np.linspace(0.0, s["speed_m_s"].max(), 2)
    ax_v.plot(MM_PER_M * v, k_d * v, color="tab:red", linewidth=2.0,
              label=f"$k_d$ v, $k_d$ = {k_d:.2f} N s/m")
    ax_v.set_xlabel("sliding speed [mm/s]")
    ax_v.set_ylabel("friction less the fitted μ term [N]")
    ax_v.set_title("sliding: the viscous part")
    handles, labels = ax_v.get_legend_handles_labels()
    ax_v.legend([handles[1], handles[0], handles[2]], [labels[1], labels[0], labels[2]],
                fontsize=8, loc="upper left")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", required=True, help="sysid --plot-data DIR")
    parser.add_argument("--json", help="sysid --json summary (the intervals in the legends)")
    parser.add_argument("--out", required=True, help="the PNG to write")
    parser.add_argument("--max-points", type=int, default=3000,
                        help="measured points drawn per panel at most (default 3000)")
    parser.add_argument("--title", default="Pad identification (tools/sysid)")
    args = parser.parse_args()
    if args.max_points < 1:
        parser.error("--max-points must be positive")
    if not os.path.isdir(args.data):
        print(f"plot_sysid: {args.data} is not a directory", file=sys.stderr)
        return 2
    try:
        indentation = read_csv(os.path.join(args.data, "indentation.csv"), INDENTATION)
        sliding = read_csv(os.path.join(args.data, "sliding.csv"), SLIDING)
        summary = load_json(args.json)
    except (OSError, ValueError, IndexError) as e:  # json.JSONDecodeError is a ValueError
        print(f"plot_sysid: {e}", file=sys.stderr)
        return 2
    has_indentation = indentation is not None and indentation["force_n"].size > 0
    has_sliding = sliding is not None and sliding["friction_n"].size > 0
    if not has_indentation and not has_sliding:
        print(f"plot_sysid: no samples in {args.data} (indentation.csv, sliding.csv)",
              file=sys.stderr)
        return 1
    panels = (1 if has_indentation else 0) + (2 if has_sliding else 0)
    widths = ([1.0] if has_indentation else []) + ([1.25, 0.9] if has_sliding else [])
    fig, axes = plt.subplots(1, panels, figsize=(5.6 * panels, 5.0), width_ratios=widths,
                             squeeze=False)
    axes = list(axes[0])
    if has_indentation:
        plot_indentation(axes.pop(0), indentation, summary.get("hertz", {}), args.max_points)
    if has_sliding:
        plot_sliding(axes[0], axes[1], fig, sliding, summary.get("friction", {}),
                     args.max_points)
    for ax in fig.axes:
        if ax.get_label() != "<colorbar>":
            ax.grid(True, alpha=0.3)
    fig.suptitle(args.title)
    fig.tight_layout()
    try:
        fig.savefig(args.out, dpi=120)
    except OSError as e:
        print(f"plot_sysid: {e}", file=sys.stderr)
        return 2
    plt.close(fig)
    return 0


if __name__ == "__main__":
    sys.exit(main())
