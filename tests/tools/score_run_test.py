#!/usr/bin/python3
"""tools/scripts/score_run.py on a synthetic run whose scores are known in closed form: the true
contact point 1 mm off the reference in the plane (and 5 mm along the normal, which must not
count), the true force 0.5 N above the desired, the firmware's clock 0.3 ms off the truth's
(joined) and one truth row missing (its firmware row not joined)."""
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
SCRIPT = os.path.join(HERE, "..", "..", "tools", "scripts", "score_run.py")

PERIOD = 1e-3  # [s]
ROWS = 2000
TRACK = range(500, 1500)  # rows in the tracking phase
OFFSET = 1e-3  # [m] in the plane
DEPTH = 5e-3  # [m] along the normal
FORCE_D = 3.0  # [N]
FORCE_ERROR = 0.5  # [N]
PEAK = 7.0  # [N] outside tracking
SKEW = 0.3e-3  # [s]
LOST = 1000  # a tracking row the truth misses


def write(path, header, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


def make_run(directory):
    truth, fw = [], []
    for k in range(ROWS):
        t = k * PERIOD
        th = 2 * math.pi * t / 2.0
        ref = (0.5 + 0.05 * math.cos(th), 0.05 * math.sin(th), 0.1)
        tracking = k in TRACK
        force = FORCE_D + FORCE_ERROR if tracking else (PEAK if k == 100 else 0.0)
        # The contact 1 mm off along the path's radial direction and 5 mm below.
        contact = (ref[0] + OFFSET * math.cos(th), ref[1] + OFFSET * math.sin(th), ref[2] - DEPTH)
        if k != LOST:
            truth.append([f"{t:.4f}", force, *contact])
        t_fw = t + SKEW if k != LOST else t  # 1 ms from the truth rows either side: not joined
        fw.append([f"{t_fw:.6f}", "track" if tracking else "approach", force, FORCE_D, *ref])
    truth_csv = os.path.join(directory, "truth.csv")
    fw_csv = os.path.join(directory, "firmware.csv")
    write(truth_csv, ["t", "normal_force", "contact_x", "contact_y", "contact_z"], truth)
    write(fw_csv, ["t", "state", "normal_force", "force_desired", "tip_ref_x", "tip_ref_y",
                   "tip_ref_z"], fw)
    fw_json = os.path.join(directory, "firmware.json")
    with open(fw_json, "w") as f:
        f.write('{"rmse_path_m": 0.002, "rmse_force_n": nan, "max_force_n": 6.5,'
                ' "completed": true}')
    return truth_csv, fw_csv, fw_json


class ScoreRunTest(unittest.TestCase):
    def test_scores_a_known_run_and_writes_its_files(self):
        with tempfile.TemporaryDirectory() as d:
            truth_csv, fw_csv, fw_json = make_run(d)
            merged = os.path.join(d, "merged.json")
            r = subprocess.run([sys.executable, SCRIPT, "--truth", truth_csv, "--firmware", fw_csv,
                                "--firmware-json", fw_json, "--out-dir", d, "--json", merged],
                               capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stderr)
            with open(os.path.join(d, "score.json")) as f:
                score = json.load(f)
            self.assertAlmostEqual(score["rmse_path_m"], OFFSET, delta=1e-9)
            self.assertAlmostEqual(score["rmse_force_n"], FORCE_ERROR, delta=1e-9)
            self.assertAlmostEqual(score["max_force_n"], PEAK)
            self.assertEqual(score["tracking_samples"], len(TRACK))
            self.assertEqual(score["matched_samples"], len(TRACK) - 1)
            self.assertAlmostEqual(score["tracking_seconds"], len(TRACK) * PERIOD, delta=1e-6)
            self.assertGreater(os.path.getsize(os.path.join(d, "plot.png")), 0)
            with open(merged) as f:
                m = json.load(f)
            self.assertAlmostEqual(m["rmse_path_m"], OFFSET, delta=1e-9)
            self.assertEqual(m["firmware_rmse_path_m"], 0.002)
            self.assertIsNone(m["firmware_rmse_force_n"])  # the firmware's "nan" read as null
            self.assertEqual(m["firmware_max_force_n"], 6.5)
            self.assertTrue(m["completed"])
            self.assertIn("ground truth", m["score_source"])

    def test_join_takes_the_nearest_row_within_the_skew(self):
        spec = importlib.util.spec_from_file_location("score_run", SCRIPT)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        import numpy as np
        idx = module.join_nearest(np.array([0.0, 0.0014, 0.0031, 0.01]),
                                  np.array([0.0, 0.001, 0.002, 0.003]), 0.5e-3)
        self.assertEqual(idx.tolist(), [0, 1, 3, -1])

    def test_a_run_without_tracking_exits_1(self):
        with tempfile.TemporaryDirectory() as d:
            truth_csv, fw_csv, _ = make_run(d)
            with open(fw_csv) as f:
                text = f.read().replace(",track,", ",hold,")
            with open(fw_csv, "w") as f:
                f.write(text)
            r = subprocess.run([sys.executable, SCRIPT, "--truth", truth_csv, "--firmware", fw_csv,
                                "--out-dir", d], capture_output=True, text=True)
            self.assertEqual(r.returncode, 1, r.stderr)

    def test_a_missing_column_exits_2(self):
        with tempfile.TemporaryDirectory() as d:
            truth_csv, fw_csv, _ = make_run(d)
            write(truth_csv, ["t", "normal_force"], [["0.0", "1.0"]])
            r = subprocess.run([sys.executable, SCRIPT, "--truth", truth_csv, "--firmware", fw_csv,
                                "--out-dir", d], capture_output=True, text=True)
            self.assertEqual(r.returncode, 2)
            self.assertIn("contact_x", r.stderr)


if __name__ == "__main__":
    unittest.main()
