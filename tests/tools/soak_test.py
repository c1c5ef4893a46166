#!/usr/bin/python3
"""tools/soak/soak.py's aggregation and verdict on synthetic summaries whose figures are known
(a clean soak passes; one late answer, fault, allocation, dropped record or a crashed run each
fails it, named), and with --demo EXE one short lockstep run end to end: its soak.json sums
what runs.jsonl holds and the exit status follows the problems it names."""
import importlib.util
import json
import os
import subprocess
import sys
import tempfile
import unittest

sys.dont_write_bytecode = True  # no __pycache__ beside the script in the source tree

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, "..", "..", "tools", "soak", "soak.py")
spec = importlib.util.spec_from_file_location("soak", SCRIPT)
soak = importlib.util.module_from_spec(spec)
spec.loader.exec_module(soak)
DEMO = None


def firmware(p50=30.0, p99=60.0, mx=200.0, **over):
    fw = {"completed": True, "error": "", "faults": "", "sim_seconds": 30.0, "cycles": 30000,
          "allocations_after_init": 0, "log_records_dropped": 0, "log_write_errors": 0,
          "log_records_capped": 0, "log_records_written": 30000, "deadline_misses": 0,
          "control_cycle_us": {"p50": p50, "p99": p99, "max": mx},
          "receive_wait_us": {"p50": p50 / 2, "p99": p99 / 2, "max": mx / 2},
          "robot_timing": {"answer_us": {"p50": p50 * 2, "p99": p99 * 2, "p999": p99 * 3,
                                         "max": mx * 2},
                           "late_answers": 0, "answer_gaps_over_timeout": 0,
                           "control_stalls": 0, "wake_stalls": 0, "robot_late": 0,
                           "max_answer_gap_us": 1100.0, "max_robot_wait_us": 1000.0,
                           "late_answer_events": []}}
    for key, value in over.items():
        if key in fw["robot_timing"]:
            fw["robot_timing"][key] = value
        else:
            fw[key] = value
    return fw


def sim(**over):
    s = {"late": 0, "lost_commands": 0, "commanding_ends": 1, "faults_injected": 0,
         "skipped_periods": 0}
    s.update(over)
    return s


def verdict(rows):
    agg = soak.aggregate(rows)
    return agg, soak.problems(agg)


class Aggregation(unittest.TestCase):
    def clean(self):
        return [soak.run_figures("circle", 0, firmware(30, 60, 200), sim(), 40.0),
                soak.run_figures("eight", 0, firmware(10, 90, 150), sim(), 40.0),
                soak.run_figures("line", 0, firmware(20, 50, 900), sim(), 40.0)]

    def test_clean_soak_passes_with_medians_and_worst_cases(self):
        agg, bad = verdict(self.clean())
        self.assertEqual(bad, [])
        self.assertEqual(agg["runs"], 3)
        self.assertEqual(agg["runs_completed"], 3)
        self.assertEqual(agg["cycles"], 90000)
        self.assertEqual(agg["control_cycle_us"]["median_p50"], 20)
        self.assertEqual(agg["control_cycle_us"]["worst_p99"], 90)
        self.assertEqual(agg["control_cycle_us"]["worst_max"], 900)
        self.assertEqual(agg["answer_us"]["worst_p999"], 270)
        self.assertEqual(agg["receive_wait_us"]["worst_max"], 450)
        self.assertIn("median p50", soak.report(agg))

    def fails_with(self, name, rows, count=1):
        agg, bad = verdict(rows)
        self.assertIn(f"{name} = {count}", bad)
        return agg

    def test_one_late_answer_fails_it_and_is_listed(self):
        rows = self.clean()
        event = {"t": 12.5, "state": "settle", "answer_us": 6100.0, "wait_us": 5900.0,
                 "robot_wait_us": 10.0}
        rows[1] = soak.run_figures("eight", 0, firmware(late_answers=1,
                                                        late_answer_events=[event]), sim(), 40)
        agg = self.fails_with("late_answers", rows)
        self.assertEqual(agg["late_answer_events"][0]["run"], 2)
        self.assertEqual(agg["late_answer_events"][0]["state"], "settle")
        self.assertIn("state=settle", soak.report(agg))

    def test_a_fault_fails_it(self):
        rows = self.clean()
        rows[2] = soak.run_figures("line", 3, firmware(completed=False,
                                                       faults="force_limit@3.2"), sim(), 40)
        agg = self.fails_with("faults", rows)
        self.assertEqual(agg["runs_failed"], 1)
        self.assertIn("force_limit@3.2", agg["fault_list"][0])

    def test_a_crashed_run_fails_it(self):
        rows = self.clean()
        rows[0] = soak.run_figures("circle", 1, {}, {}, 1.0)
        self.fails_with("runs_failed", rows)
        self.fails_with("faults", rows)

    def test_each_counter_fails_it(self):
        for name in ("allocations_after_init", "log_records_dropped", "log_write_errors",
                     "log_records_capped", "deadline_misses"):
            with self.subTest(name):
                rows = self.clean()
                rows[0] = soak.run_figures("circle", 0, firmware(**{name: 2}), sim(), 40)
                self.fails_with(name, rows, 2)

    def test_the_simulators_counts_fail_it_but_one_commanding_end_is_the_runs_end(self):
        for key, name in (("late", "sim_late_commands"), ("lost_commands", "sim_lost_commands"),
                          ("faults_injected", "sim_faults_injected")):
            with self.subTest(key):
                rows = self.clean()
                rows[1] = soak.run_figures("eight", 0, firmware(), sim(**{key: 4}), 40)
                self.fails_with(name, rows, 4)
        rows = self.clean()
        rows[1] = soak.run_figures("eight", 0, firmware(), sim(commanding_ends=2), 40)
        self.fails_with("sim_commanding_ends", rows)

    def test_stalls_and_a_late_robot_are_told_but_do_not_fail_it(self):
        rows = self.clean()
        rows[0] = soak.run_figures("circle", 0, firmware(control_stalls=3, wake_stalls=2,
                                                         robot_late=5,
                                                         answer_gaps_over_timeout=1), sim(), 40)
        agg, bad = verdict(rows)
        self.assertEqual(bad, [])
        self.assertEqual((agg["control_stalls"], agg["wake_stalls"], agg["robot_late"],
                          agg["answer_gaps_over_timeout"]), (3, 2, 5, 1))

    def test_lockstep_does_not_judge_timing_but_the_rest(self):
        rows = self.clean()
        rows[0] = soak.run_figures("circle", 0, firmware(late_answers=3, deadline_misses=2,
                                                         allocations_after_init=1), sim(), 40)
        agg = soak.aggregate(rows, "lockstep")
        self.assertEqual(soak.problems(agg), ["allocations_after_init = 1"])
        self.assertIn("late_answers = 3", soak.problems(soak.aggregate(rows, "realtime")))

    def test_no_run_fails_it(self):
        self.assertIn("no run", verdict([])[1])


class ShortLockstepRun(unittest.TestCase):
    def test_soak_json_sums_its_runs_and_the_status_follows_its_problems(self):
        if DEMO is None:
            self.skipTest("no --demo given")
        with tempfile.TemporaryDirectory() as out:
            cmd = [sys.executable, SCRIPT, "--demo", DEMO, "--out", out, "--runs", "2",
                   "--tasks", "circle,line", "--duration", "2", "--clock", "lockstep"]
            done = subprocess.run(cmd, capture_output=True, text=True)
            print(done.stdout[-3000:], done.stderr[-2000:])
            with open(os.path.join(out, "soak.json")) as f:
                agg = json.load(f)
            with open(os.path.join(out, "runs.jsonl")) as f:
                rows = [json.loads(line) for line in f]
            self.assertEqual(len(rows), 2)
            self.assertEqual([r["task"] for r in rows], ["circle", "line"])
            self.assertEqual(agg["runs_completed"], 2)
            self.assertGreater(agg["cycles"], 4000)  # 2 x (2 s tracked + the landing) at 1 kHz
            for name in soak.MUST_BE_ZERO + soak.INFORMATION:
                self.assertEqual(agg[name], sum(r[name] for r in rows), name)
            self.assertEqual(done.returncode, 1 if agg["problems"] else 0)
            self.assertIn("histogram [us]", done.stdout)
            # Runs that passed leave no folder behind (the logs are bounded by one run).
            kept = [d for d in os.listdir(out) if d.startswith("run-")]
            self.assertEqual(len(kept), sum(1 for r in rows
                                            if soak.problems(soak.aggregate([r], "lockstep"))))


if __name__ == "__main__":
    if len(sys.argv) > 2 and sys.argv[1] == "--demo":
        DEMO = sys.argv[2]
        del sys.argv[1:3]
    unittest.main()
