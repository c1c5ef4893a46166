#!/usr/bin/python3
"""tools/scripts/plot_sysid.py on synthetic sysid --plot-data files made from known parameters
(the Hertz law with a series compliance, the friction law with planted outliers): it draws the
figure with and without the --json summary, reads mu and k_d back from the fitted values, exits
1 when there is nothing to plot and 2 on bad arguments or unreadable input."""
import csv
import importlib.util
import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

sys.dont_write_bytecode = True  # no __pycache__ beside the script in the source tree

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, "..", "..", "tools", "scripts", "plot_sysid.py")

R = 0.015  # [m] tip radius
NU = 0.49  # [-]
E = 50e3  # [Pa]
COMPLIANCE = 2.5e-5  # [m/N]
MU = 0.45  # [-]
K_D = 13.0  # [N s/m]
E_STAR = E / (1 - NU * NU)
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def write(path, header, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


def model_depth(force):
    """(9 F^2 / (16 E*^2 R))^(1/3) + c F: the tip's travel below the true surface."""
    return (9 * force * force / (16 * E_STAR * E_STAR * R)) ** (1 / 3) + COMPLIANCE * force


def friction_law(fn, v):
    a2 = R * (9 * fn * fn / (16 * E_STAR * E_STAR * R)) ** (1 / 3)
    return MU * fn * (1 + (2 * NU - 1) * 3 * a2 / (10 * R * R)) + K_D * v


def make_data(directory, indentation=True, sliding=True):
    if indentation:
        rows = []
        for k in range(400):
            force = 0.2 + 6.3 * 0.5 * (1 - math.cos(2 * math.pi * k / 200))
            depth = model_depth(force)
            rows.append([depth + 2e-5 * math.sin(7 * k), force, depth])
        write(os.path.join(directory, "indentation.csv"), ["depth_m", "force_n", "depth_fit_m"],
              rows)
    if sliding:
        rows = []
        for k in range(600):
            fn = 2 + 3 * (k % 60) / 59
            v = 0.005 + 0.04 * (k // 60) / 9
            fit = friction_law(fn, v)
            measured = fit + 0.03 * math.sin(3 * k) + (1.0 if k % 50 == 0 else 0.0)
            weight = 0.05 if k % 50 == 0 else 1.0
            rows.append([fn, v, measured, fit, weight])
        write(os.path.join(directory, "sliding.csv"),
              ["normal_force_n", "speed_m_s", "friction_n", "friction_fit_n", "weight"], rows)
    path = os.path.join(directory, "sysid.json")
    with open(path, "w") as f:
        json.dump({"hertz": {"young_modulus_pa": E, "young_modulus_ci95": 150.0, "offset_m": 8e-4,
                             "offset_ci95": 2e-6, "compliance_m_per_n": COMPLIANCE,
                             "compliance_ci95": 1e-6, "r_squared": 0.9999, "rms_m": 2e-5,
                             "samples": 400},
                   "friction": {"mu": MU, "mu_ci95": 5e-4, "k_d": K_D, "k_d_ci95": 0.05,
                                "r_squared": 0.98, "rms_n": 0.06, "samples": 600,
                                "downweighted": 12}}, f)
    return path


def run(*args):
    return subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True)


def is_png(path):
    if not os.path.exists(path) or os.path.getsize(path) == 0:
        return False
    with open(path, "rb") as f:
        return f.read(len(PNG_SIGNATURE)) == PNG_SIGNATURE


class PlotSysidTest(unittest.TestCase):
    def test_draws_the_figure_from_both_files_and_the_summary(self):
        with tempfile.TemporaryDirectory() as d:
            summary = make_data(d)
            out = os.path.join(d, "fig.png")
            r = run("--data", d, "--json", summary, "--out", out)
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertTrue(is_png(out))

    def test_draws_either_file_alone_without_the_summary(self):
        for indentation in (True, False):
            with tempfile.TemporaryDirectory() as d:
                make_data(d, indentation=indentation, sliding=not indentation)
                out = os.path.join(d, "fig.png")
                r = run("--data", d, "--out", out, "--max-points", "100")
                self.assertEqual(r.returncode, 0, r.stderr)
                self.assertTrue(is_png(out))

    def test_reads_mu_and_k_d_back_from_the_fitted_values(self):
        spec = importlib.util.spec_from_file_location("plot_sysid", SCRIPT)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        with tempfile.TemporaryDirectory() as d:
            make_data(d, indentation=False)
            sliding = module.read_csv(os.path.join(d, "sliding.csv"), module.SLIDING)
        mu, k_d = module.friction_terms(sliding)
        self.assertAlmostEqual(mu, MU, delta=1e-9)
        self.assertAlmostEqual(k_d, K_D, delta=1e-7)
        self.assertEqual(module.every_kth(10, 3).tolist(), [0, 4, 8])

    def test_nothing_to_plot_exits_1(self):
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "fig.png")
            self.assertEqual(run("--data", d, "--out", out).returncode, 1)
            write(os.path.join(d, "sliding.csv"),
                  ["normal_force_n", "speed_m_s", "friction_n", "friction_fit_n", "weight"], [])
            self.assertEqual(run("--data", d, "--out", out).returncode, 1)
            self.assertFalse(os.path.exists(out))

    def test_bad_arguments_or_unreadable_input_exit_2(self):
        with tempfile.TemporaryDirectory() as d:
            summary = make_data(d)
            out = os.path.join(d, "fig.png")
            self.assertEqual(run("--data", d, "--out", out, "--bogus").returncode, 2)
            self.assertEqual(run("--data", d).returncode, 2)  # no --out
            self.assertEqual(run("--data", os.path.join(d, "missing"), "--out", out).returncode,
                             2)
            with open(summary, "w") as f:
                f.write("{not json")
            self.assertEqual(run("--data", d, "--json", summary, "--out", out).returncode, 2)
            write(os.path.join(d, "indentation.csv"), ["depth_m", "force_n"], [[1e-3, 1.0]])
            r = run("--data", d, "--out", out)
            self.assertEqual(r.returncode, 2)
            self.assertIn("depth_fit_m", r.stderr)
            self.assertFalse(os.path.exists(out))


if __name__ == "__main__":
    unittest.main()
