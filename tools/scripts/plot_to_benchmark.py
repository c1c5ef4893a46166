#!/usr/bin/python3
"""Two-panel plot of to_benchmark's CSV (the paper's Fig. 7): normalised cost and constraint
residual against DDP iterations, one line per method. Debian's python3-matplotlib.

usage: /usr/bin/python3 plot_to_benchmark.py RESULTS.csv OUT.png
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main() -> int:
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    series: dict[str, list[tuple[int, float, float]]] = {}
    with open(sys.argv[1], newline="") as f:
        for row in csv.DictReader(f):
            series.setdefault(row["method"], []).append(
                (int(row["ddp_iterations"]), float(row["normalised_cost"]), float(row["residual"])))
    fig, (ax_cost, ax_res) = plt.subplots(1, 2, figsize=(11, 4.2))
    for name, points in series.items():
        it = [p[0] for p in points]
        ax_cost.plot(it, [p[1] for p in points], marker=".", label=name)
        ax_res.plot(it, [max(p[2], 1e-12) for p in points], marker=".", label=name)
    ax_cost.set_xlabel("DDP iterations (Ipopt: iterations)")
    ax_cost.set_ylabel("cost / cost of the initial guess")
    ax_cost.set_yscale("log")
    ax_res.set_xlabel("DDP iterations (Ipopt: iterations)")
    ax_res.set_ylabel("constraint residual")
    ax_res.set_yscale("log")
    ax_res.axhline(1e-2, color="grey", linestyle="--", linewidth=0.8)
    for ax in (ax_cost, ax_res):
        ax.grid(True, which="both", alpha=0.3)
    ax_cost.legend(fontsize=8)
    fig.suptitle("Solver comparison on the 3 N circle (N = 50, dt = 0.02 s)")
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=120)
    return 0


if __name__ == "__main__":
    sys.exit(main())
