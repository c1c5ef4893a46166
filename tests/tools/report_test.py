#!/usr/bin/python3
"""tools/report/report.py on the checked-in outputs of a quick run (tools/report/quick_run/):
it builds, every figure it names exists, and its tables carry the inputs' numbers; with no
input it says so for every section and exits 1, with some it reports those and names the rest."""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

sys.dont_write_bytecode = True  # no __pycache__ beside the script in the source tree

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..")
SCRIPT = os.path.join(ROOT, "tools", "report", "report.py")
QUICK_RUN = os.path.join(ROOT, "tools", "report", "quick_run")
PYTHON = "/usr/bin/python3"
FIGURE = re.compile(r"!\[[^\]]*\]\(([^)]+)\)")


def build(inputs, out):
    return subprocess.run([PYTHON, SCRIPT, "--inputs", inputs, "--out", out],
                          capture_output=True, text=True)


def load(*parts):
    with open(os.path.join(QUICK_RUN, *parts)) as f:
        return json.load(f)


class QuickRun(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.result = build(QUICK_RUN, cls.tmp.name)
        path = os.path.join(cls.tmp.name, "report.md")
        cls.text = open(path).read() if os.path.exists(path) else ""

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_it_builds(self):
        self.assertEqual(self.result.returncode, 0, self.result.stderr)

    def test_every_figure_it_names_exists(self):
        names = FIGURE.findall(self.text)
        # The identification fit, the grid's RMSE chart, the solver comparison and the runs
        # whose figures the quick run kept.
        kept = [r for r in load("grid", "grid.json")["runs"]
                if os.path.exists(os.path.join(QUICK_RUN, "grid", r["figure"]))]
        self.assertGreaterEqual(len(kept), 1)
        self.assertEqual(len(names), 3 + len(kept))
        for name in names:
            path = os.path.join(self.tmp.name, name)
            self.assertTrue(os.path.isfile(path), name)
            with open(path, "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n", name)

    def test_the_tables_carry_the_inputs_numbers(self):
        sysid = load("sysid", "sysid.json")
        self.assertIn(f"| E [kPa] | {sysid['hertz']['young_modulus_pa'] * 1e-3:.5g} |", self.text)
        self.assertIn(f"| mu [-] | {sysid['friction']['mu']:.5g} |", self.text)
        for run in load("grid", "grid.json")["runs"]:
            self.assertIn(f"{run['rmse_path_m']:.3g}", self.text, run)
            self.assertIn(f"{run['rmse_force_n']:.3g}", self.text, run)
        for method in load("benchmark", "to_benchmark.json")["methods"]:
            self.assertIn(f"| {method['name']} |", self.text)
        self.assertIn("Table II", self.text)
        self.assertIn("Table III", self.text)
        self.assertNotIn("Not run", self.text)


class MissingInputs(unittest.TestCase):
    def test_no_input_says_so_and_exits_1(self):
        with tempfile.TemporaryDirectory() as inputs, tempfile.TemporaryDirectory() as out:
            result = build(inputs, out)
            self.assertEqual(result.returncode, 1)
            text = open(os.path.join(out, "report.md")).read()
            self.assertEqual(text.count("Not run"), 4)
            self.assertEqual(FIGURE.findall(text), [])

    def test_the_identification_alone_is_reported_and_the_rest_named_missing(self):
        with tempfile.TemporaryDirectory() as inputs, tempfile.TemporaryDirectory() as out:
            shutil.copytree(os.path.join(QUICK_RUN, "sysid"), os.path.join(inputs, "sysid"))
            result = build(inputs, out)
            self.assertEqual(result.returncode, 0, result.stderr)
            text = open(os.path.join(out, "report.md")).read()
            self.assertIn("Not run (no grid/grid.json)", text)
            self.assertIn("Not run (no benchmark/to_benchmark.json)", text)
            self.assertEqual(FIGURE.findall(text), ["figures/sysid_fit.png"])

    def test_a_missing_inputs_directory_is_a_usage_error(self):
        with tempfile.TemporaryDirectory() as out:
            self.assertEqual(build(os.path.join(out, "nowhere"), out).returncode, 2)


if __name__ == "__main__":
    unittest.main()
