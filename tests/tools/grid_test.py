#!/usr/bin/python3
"""tools/experiments/grid.py's checks and tables on synthetic rows whose verdicts are known: the
paper's ordering holds or is broken by one run, a margin admits a near tie, a faulted run fails
its checks, and the Markdown table shows every run's RMSE beside the paper's value."""
import importlib.util
import math
import os
import sys
import unittest

sys.dont_write_bytecode = True  # no __pycache__ beside the script in the source tree

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, "..", "..", "tools", "experiments", "grid.py")
spec = importlib.util.spec_from_file_location("grid", SCRIPT)
grid = importlib.util.module_from_spec(spec)
spec.loader.exec_module(grid)

# (path [m], force [N]) per mode: the ordering holds and mpc_fc meets both surfaces' targets.
GOOD = {"offline": (4e-3, 0.7), "offline_fc": (4e-3, 0.5), "mpc_fc": (0.5e-3, 0.08)}


def rows(override=None):
    out = []
    for surface, pulsation in grid.SURFACES:
        for task in grid.TASKS:
            for mode in grid.MODES:
                path, force = GOOD[mode]
                row = {"task": task, "surface": surface, "pulsation_mm": pulsation,
                       "mode": mode, "completed": True, "exit_status": 0,
                       "rmse_path_m": path, "rmse_force_n": force, "mpc_rate_hz": 100.0,
                       "cycle_p99_us": 40.0, "faults": "", "wall_seconds": 1.0,
                       "figure": f"runs/{task}-{surface}-{mode}/plot.png"}
                if override:
                    override(row)
                out.append(row)
    return out


def failed(results):
    return sorted(c["name"] for c in results if not c["passed"])


class Checks(unittest.TestCase):
    def test_the_papers_ordering_passes_every_check(self):
        results = grid.checks(rows(), margin=0.0)
        # 6 force-control checks, 3 x 2 pulsing MPC checks, 6 targets, 18 completions.
        self.assertEqual(len(results), 6 + 6 + 6 + 18)
        self.assertEqual(failed(results), [])

    def test_mpc_worse_on_the_pulsing_eight_fails_that_check_alone(self):
        def worse(row):
            if (row["task"], row["surface"], row["mode"]) == ("eight", "pulsing", "mpc_fc"):
                row["rmse_path_m"] = 5e-3
        self.assertEqual(failed(grid.checks(rows(worse), 0.0)),
                         ["eight pulsing: mpc_fc path < offline_fc",
                          "eight pulsing: mpc_fc target"])

    def test_a_margin_admits_a_near_tie_and_no_more(self):
        def tie(row):
            if (row["task"], row["mode"]) == ("line", "offline_fc"):
                row["rmse_force_n"] = 0.7 * 1.05  # 5 % worse than offline
        self.assertIn("line static: offline_fc force < offline",
                      failed(grid.checks(rows(tie), 0.0)))
        self.assertEqual(failed(grid.checks(rows(tie), 0.1)), [])

    def test_a_faulted_run_fails_its_comparisons_and_its_completion(self):
        def fault(row):
            if (row["task"], row["surface"], row["mode"]) == ("circle", "static", "offline"):
                row["completed"] = False
                row["faults"] = "fri_quality@9.8"
        self.assertEqual(failed(grid.checks(rows(fault), 0.0)),
                         ["circle static offline: completed",
                          "circle static: offline_fc force < offline"])

    def test_a_grid_without_a_mode_skips_its_comparisons(self):
        partial = [r for r in rows() if r["mode"] == "mpc_fc"]
        names = [c["name"] for c in grid.checks(partial, 0.0)]
        self.assertFalse(any("<" in n for n in names))
        self.assertEqual(len(names), 6 + 6)


class Table(unittest.TestCase):
    def test_every_run_and_the_papers_value_are_in_the_table(self):
        data = rows()
        data[0]["rmse_path_m"] = 1.234e-3
        text = grid.markdown(data, grid.checks(data, 0.0), "synthetic")
        self.assertIn("| without FC (`offline`) | 0.00123 (0.284)", text)
        self.assertIn("0.08 (0.573)", text)  # MPC + FC pulsing circle force, Table II
        self.assertEqual(text.count("[plot](runs/"), 18)
        self.assertNotIn("FAIL", text)

    def test_non_finite_values_show_as_a_dash(self):
        self.assertEqual(grid.cell(math.nan), "-")


class DemoCommand(unittest.TestCase):
    def test_the_solver_reaches_the_demo_only_when_chosen(self):
        args = ("demo", "runs/x", "runs/x/summary.json", "circle", 3.0, "mpc_fc", "lockstep",
                5.0, "mujoco")
        default = grid.demo_command(*args, None)
        self.assertNotIn("--solver", default)
        for solver in grid.SOLVERS:
            cmd = grid.demo_command(*args, solver)
            i = cmd.index("--solver")
            self.assertEqual(cmd[i + 1], solver)
            # The plant's options stay the last, as the demo's --sim takes them.
            self.assertEqual(cmd[-2:], ["--sim", "--contact mujoco"])
            self.assertEqual([c for c in cmd if c not in ("--solver", solver)], default)


if __name__ == "__main__":
    unittest.main()
