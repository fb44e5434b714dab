#!/usr/bin/python3
"""Unit tests of orchestration/report (issue 8, outputs): statistics, Table 3, figures, CLI.

Run: /usr/bin/python3 tests/unit/report/test_report.py [StatsTest|ExperimentReportTest|...]
Every expected number below is computed by hand (or by brute-force enumeration) in the test,
never by the code under test.
"""
import csv
import itertools
import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

sys.dont_write_bytecode = True  # importing the report modules must not litter the tree

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(
    __file__)))))
REPORT_DIR = os.path.join(ROOT, "orchestration", "report")
sys.path.insert(0, REPORT_DIR)

import report_data as rd  # noqa: E402
import report_stats as rs  # noqa: E402

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def runScript(name, *args):
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONDONTWRITEBYTECODE="1")
    env.setdefault("MPLCONFIGDIR", tempfile.mkdtemp(prefix="mpl-"))
    return subprocess.run([sys.executable, os.path.join(REPORT_DIR, name), *args],
                          capture_output=True, text=True, env=env, timeout=120)


def assertPng(test, path):
    test.assertTrue(os.path.isfile(path), f"{path} not written")
    with open(path, "rb") as f:
        head = f.read(8)
    test.assertEqual(head, PNG_MAGIC, f"{path} is not a PNG")
    test.assertGreater(os.path.getsize(path), 5000, f"{path} looks empty")


# ---- synthetic experiment ------------------------------------------------------------------
# GIVEN-values chosen so the cells can be checked by hand:
#   sparse, trust-aware, distance  = 70, 71, 72        -> 71.00 ± 1.00
#   sparse, trust-aware, inputs    = 30, 34, 35        -> mean 33, var (9+1+4)/2 = 7 -> 33.0 ± 2.6
#   dense,  duration aware-unaware = 1, 2, 3, 4 (n = 4) -> t = 2.5/(sqrt(5/3)/2) = 3.873
PILOTS = {"sparse": [1, 2, 3], "dense": [1, 2, 3, 4]}


def metricsOf(forest, method, pilot):
    i = pilot - 1
    aware = method == "trust-aware"
    m = {
        "forest": forest, "method": method, "pilot": pilot, "seed": 100 + pilot,
        "reached_goal": 1, "collisions": 1 if (forest == "dense" and not aware and pilot == 2)
        else 0,
        "distance_m": (70.0 + i if aware else 71.5 + 0.1 * i),
        "duration_s": (50.0 + (i + 1) if aware else 50.0) if forest == "dense" else 45.0 + i,
        "avg_velocity_mps": 1.5 + 0.01 * i,
        "jerk_integral": (20.0 if aware else 30.0) + 2.0 * i,
        "num_inputs": ([30, 34, 35, 33][i] if aware else [35, 37, 39, 40][i]),
        "avg_trust": (0.80 if aware else 0.70) + 0.01 * i,
        "min_clearance_m": 0.4 + 0.05 * i,
        "planner_cycle_ms_p50": 2.0 + 0.1 * i,
        "planner_cycle_ms_p99": 6.0 + i,
    }
    return m


def writeTimeline(path, pilot, aware, duration_s=35.0, collision_at_s=None):
    t = np.arange(0.0, duration_s, 0.05)
    x = 70.0 * t / t[-1]
    y = (1.5 + 0.3 * pilot) * np.sin(2 * math.pi * x / (35.0 if aware else 20.0))
    z = 1.2 + 0.2 * np.sin(x / 10.0)
    vx, vy, vz = np.gradient(x, t), np.gradient(y, t), np.gradient(z, t)
    trust = (0.8 if aware else 0.7) + 0.05 * np.sin(t / 5.0 + pilot)
    collisions = np.zeros_like(t)
    if collision_at_s is not None:
        collisions[t >= collision_at_s] = 1
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(rd.TIMELINE_COLUMNS)
        for k in range(t.size):
            w.writerow([f"{t[k]:.3f}", x[k], y[k], z[k], vx[k], vy[k], vz[k], 0.0, 1.8, 0.0, 0.0,
                        k // 40, trust[k], trust[k] - 0.02, 20.0, 15000.0, 2.1, 0.8,
                        int(collisions[k]), 0])


def writeForest(path, seed, count=25):
    rng = np.random.default_rng(seed)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(rd.FOREST_COLUMNS)
        for _ in range(count):
            w.writerow([rng.uniform(5, 65), rng.uniform(-9, 9), rng.uniform(0.15, 0.35),
                        rng.uniform(3, 6)])


def makeSyntheticOut(out_dir, timelines=True, skip_timelines=()):
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "flights.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=rd.FLIGHT_COLUMNS)
        w.writeheader()
        for forest, pilots in PILOTS.items():
            for pilot in pilots:
                for method in rd.METHODS:
                    m = metricsOf(forest, method, pilot)
                    w.writerow(m)
                    folder = os.path.join(out_dir, "flights",
                                          rd.flightDirName(forest, method, pilot))
                    os.makedirs(folder, exist_ok=True)
                    with open(os.path.join(folder, "metrics.json"), "w") as mf:
                        json.dump(m, mf)
                    writeForest(os.path.join(folder, "forest.csv"), seed=m["seed"])
                    name = rd.flightDirName(forest, method, pilot)
                    if timelines and name not in skip_timelines:
                        writeTimeline(os.path.join(folder, "timeline.csv"), pilot,
                                      method == "trust-aware")


def tableCells(markdown, section_prefix, density_title, method_label):
    """Cells of one method row under a density row in the Table 3 section."""
    section = markdown.split(section_prefix, 1)[1].split("\n## ", 1)[0]
    block = section.split(f"**{density_title}**", 1)[1]
    for line in block.splitlines():
        if line.startswith(f"| {method_label} |"):
            return [c.strip() for c in line.strip().strip("|").split("|")]
    raise AssertionError(f"no row {method_label} under {density_title}")


# ---- tests ---------------------------------------------------------------------------------


class StatsTest(unittest.TestCase):

    def test_paired_t_matches_hand_computation_with_both_backends(self):
        # GIVEN differences [1,2,3,4]: mean 2.5, sd sqrt(5/3), t = 2.5 / (sd / 2) = 3.8730
        t_hand = 2.5 / (math.sqrt(5.0 / 3.0) / 2.0)
        for use_scipy in (True, False):
            # WHEN tested
            t, p, df = rs.pairedTTest([1, 2, 3, 4], use_scipy=use_scipy)
            # THEN t is the hand value and p the two-sided t(3) tail (0.030466, tables)
            self.assertAlmostEqual(t, t_hand, places=12)
            self.assertAlmostEqual(t, 3.873, places=3)
            self.assertEqual(df, 3)
            self.assertAlmostEqual(p, 0.030466, places=5)

    def test_summary_without_scipy_equals_summary_with_it(self):
        # GIVEN scipy hidden (as on a machine without python3-scipy)
        with_scipy = rs.pairedSummary([3.1, 4.0, 5.2, 6.3, 2.2], [2.0, 2.5, 2.2, 2.4, 2.9])
        saved = rs._SCIPY
        try:
            rs._SCIPY = (False, None)
            without = rs.pairedSummary([3.1, 4.0, 5.2, 6.3, 2.2], [2.0, 2.5, 2.2, 2.4, 2.9])
            self.assertIn("own incomplete beta", rs.backendDescription())
        finally:
            rs._SCIPY = saved
        # THEN every number agrees (t tail and quantile from our incomplete beta)
        for key in ("t", "t_p", "ci_low", "ci_high", "wilcoxon_p"):
            self.assertAlmostEqual(with_scipy[key], without[key], places=9, msg=key)

    def test_t_quantile_fallback_matches_tables(self):
        # GIVEN the textbook 97.5 % quantiles t(3) = 3.182446, t(14) = 2.144787
        self.assertAlmostEqual(rs.studentTQuantile(0.975, 3, use_scipy=False), 3.182446, 5)
        self.assertAlmostEqual(rs.studentTQuantile(0.975, 14, use_scipy=False), 2.144787, 5)
        # and t(1) is Cauchy: P(|T| >= 1) = 1/2 exactly
        self.assertAlmostEqual(rs.studentTTwoSidedP(1.0, 1, use_scipy=False), 0.5, 12)

    def test_paired_summary_confidence_interval(self):
        # GIVEN aware - unaware = [1,2,3,4]; CI = 2.5 +- 3.182446 * sqrt(5/3)/2
        res = rs.pairedSummary([51, 52, 53, 54], [50, 50, 50, 50])
        half = 3.182446305284263 * math.sqrt(5.0 / 3.0) / 2.0
        self.assertEqual(res["n"], 4)
        self.assertAlmostEqual(res["mean_diff"], 2.5)
        self.assertAlmostEqual(res["ci_low"], 2.5 - half, places=6)
        self.assertAlmostEqual(res["ci_high"], 2.5 + half, places=6)

    def test_wilcoxon_exact_known_cases(self):
        # all four positive: W+ = 10 is the maximum, P = 1/16 each side -> p = 2/16
        w, p, n, method = rs.wilcoxonSignedRank([1, 2, 3, 4])
        self.assertEqual((w, n, method), (0.0, 4, "exact"))
        self.assertAlmostEqual(p, 0.125, places=12)
        # one negative of six: W- = 1; P(W+ >= 20) = #{subsets of 1..6 with sum <= 1}/64 = 2/64
        w, p, _, _ = rs.wilcoxonSignedRank([-1, 2, 3, 4, 5, 6])
        self.assertEqual(w, 1.0)
        self.assertAlmostEqual(p, 4.0 / 64.0, places=12)
        # ties: |d| midranks {1.5, 1.5, 3, 4}, W+ = 6; enumerated by hand: 6 of 16 sign
        # patterns have W+ >= 6, 11 have W+ <= 6 -> p = 2 * 6/16 = 0.75
        w, p, _, _ = rs.wilcoxonSignedRank([1, 1, 2, -3])
        self.assertEqual(w, 4.0)
        self.assertAlmostEqual(p, 0.75, places=12)
        # zeros are dropped
        self.assertAlmostEqual(rs.wilcoxonSignedRank([0, 1, 2, 3, 4])[1], 0.125, places=12)
        self.assertTrue(math.isnan(rs.wilcoxonSignedRank([0, 0])[1]))

    def test_wilcoxon_exact_equals_brute_force_with_ties(self):
        # GIVEN 10 integer differences with ties; THEN p equals enumeration of all 2^10 signs
        d = np.array([3, -1, 2, 2, -2, 5, 1, 4, -3, 6], dtype=float)
        ranks = rs._rankdata(np.abs(d))
        w_plus = ranks[d > 0].sum()
        sums = [sum(r for r, s in zip(ranks, signs) if s)
                for signs in itertools.product([0, 1], repeat=d.size)]
        p_hand = min(1.0, 2 * min(np.mean([s <= w_plus + 1e-9 for s in sums]),
                                  np.mean([s >= w_plus - 1e-9 for s in sums])))
        self.assertAlmostEqual(rs.wilcoxonSignedRank(d)[1], p_hand, places=12)

    def test_wilcoxon_normal_approximation_above_50(self):
        # GIVEN 60 distinct differences, 45 positive (ranks by |d|): hand z with n(n+1)/4 etc.
        d = np.array([(k + 1) * (1 if k % 4 else -1) for k in range(60)], dtype=float)
        w_minus = sum(k + 1 for k in range(60) if k % 4 == 0)
        n = 60
        z = (w_minus - n * (n + 1) / 4) / math.sqrt(n * (n + 1) * (2 * n + 1) / 24)
        w, p, _, method = rs.wilcoxonSignedRank(d)
        self.assertEqual(method, "normal")
        self.assertEqual(w, w_minus)
        self.assertAlmostEqual(p, math.erfc(abs(z) / math.sqrt(2)), places=12)

    def test_mean_std_sample_std_and_non_finite(self):
        mean, std, n = rs.meanStd([30, 34, 35, float("nan")])
        self.assertEqual(n, 3)
        self.assertAlmostEqual(mean, 33.0)
        self.assertAlmostEqual(std, math.sqrt(7.0))  # ddof = 1
        self.assertTrue(math.isnan(rs.meanStd([1.0])[1]))

    def test_weight_curves_eq38_midpoints_and_limits(self):
        p = dict(rd.DEFAULT_TRUST_WEIGHTS)
        # at T = T_H the logistic of eq. (38) is 1/2; far above, lambda_t -> lambda_t0 + Lambda_t
        self.assertAlmostEqual(float(rd.lambdaT(p["T_H"], p)), p["lambda_t0"] + p["Lambda_t"] / 2)
        self.assertAlmostEqual(float(rd.lambdaT(50.0, p)), p["lambda_t0"] + p["Lambda_t"])
        self.assertAlmostEqual(float(rd.lambdaO(p["T_L"], p)), p["lambda_o0"] + p["Lambda_o"] / 2)
        self.assertAlmostEqual(float(rd.lambdaO(50.0, p)), p["lambda_o0"])

    def test_trust_weights_read_from_yaml_or_defaulted(self):
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "planner.yaml")
            with open(path, "w") as f:
                f.write("planner:\n  trust_weights:\n    time_weight_base: 3.0\n"
                        "    trust_low: 0.5\n")
            params, source = rd.loadTrustWeights(path)
            self.assertEqual(params["lambda_t0"], 3.0)
            self.assertEqual(params["T_L"], 0.5)
            self.assertEqual(params["T_H"], 0.9)  # absent -> default, and said so
            self.assertIn("defaults for", source)
            params, source = rd.loadTrustWeights(os.path.join(tmp, "absent.yaml"))
            self.assertEqual(params, rd.DEFAULT_TRUST_WEIGHTS)
            self.assertTrue(source.startswith("defaults"))
        # the shipped planner config has every key
        if os.path.isfile(rd.DEFAULT_PLANNER_CONFIG):
            _, source = rd.loadTrustWeights()
            self.assertNotIn("default", source)


class ExperimentReportTest(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.out = os.path.join(cls.tmp.name, "out")
        makeSyntheticOut(cls.out, skip_timelines={"dense_trust-aware_p4"})
        cls.result = runScript("experiment_report.py", cls.out, "--paper-table", "--max-pilots",
                               "2")
        with open(os.path.join(cls.out, "table3.md")) as f:
            cls.markdown = f.read()

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_exit_code_and_outputs(self):
        self.assertEqual(self.result.returncode, 0, self.result.stderr)
        self.assertTrue(os.path.isfile(os.path.join(self.out, "paired_differences.csv")))
        # --paper-table prints the comparison with the paper's sparse inputs 39 -> 34 (-12.8 %)
        self.assertIn("Paper: change", self.result.stdout)
        self.assertIn("-12.8 %", self.result.stdout)

    def test_table3_cells_are_hand_computed_mean_std(self):
        cells = tableCells(self.markdown, "## Ours", "Sparse (50 trees)", "Trust-aware")
        self.assertEqual(cells[1], "71.00 ± 1.00")  # distance 70, 71, 72
        self.assertEqual(cells[5], "33.0 ± 2.6")  # inputs 30, 34, 35: sqrt(7) = 2.65
        self.assertEqual(cells[4], "22.00 ± 2.00")  # jerk 20, 22, 24
        cells = tableCells(self.markdown, "## Ours", "Dense (200 trees)", "Trust-unaware")
        self.assertEqual(cells[2], "50.00 ± 0.00")  # duration 50 x 4
        self.assertNotIn("Medium", self.markdown.split("## Ours", 1)[1].split("## Paper")[0])

    def test_paper_table_copied_verbatim(self):
        cells = tableCells(self.markdown, "## Paper", "Dense (200 trees)", "Trust-aware")
        self.assertEqual(cells[1:], ["71.38 ± 2.00", "49.86 ± 1.05", "1.43 ± 0.08",
                                     "48.11 ± 9.44", "43 ± 5", "0.693 ± 0.023"])
        # the paper's own relative changes (sec. 6.2): jerk -22.5 % sparse, -43.2 % dense
        self.assertIn("-22.5 %", self.markdown)
        self.assertIn("-43.2 %", self.markdown)

    def test_relative_change_of_ours(self):
        # sparse inputs: unaware 35, 37, 39 -> 37; aware 33: (33 - 37)/37 = -10.8 %
        section = self.markdown.split("**Sparse (50 trees)**", 2)[2]
        row = next(line for line in section.splitlines() if line.startswith("| Num. Inputs"))
        self.assertIn("-10.8 %", row)

    def test_paired_differences_csv_matches_hand_values(self):
        with open(os.path.join(self.out, "paired_differences.csv")) as f:
            rows = {(r["forest"], r["metric"]): r for r in csv.DictReader(f)}
        r = rows[("dense", "duration_s")]  # aware - unaware = 1, 2, 3, 4
        self.assertEqual(int(r["n"]), 4)
        self.assertAlmostEqual(float(r["mean_diff"]), 2.5)
        self.assertAlmostEqual(float(r["t_stat"]), 3.873, places=3)
        self.assertAlmostEqual(float(r["t_pvalue"]), 0.0305, places=4)
        self.assertAlmostEqual(float(r["wilcoxon_pvalue"]), 0.125, places=9)
        self.assertAlmostEqual(float(r["ci95_low"]), 0.4457, places=3)
        r = rows[("sparse", "num_inputs")]  # 30-35, 34-37, 35-39 = -5, -3, -4
        self.assertAlmostEqual(float(r["mean_diff"]), -4.0)
        self.assertAlmostEqual(float(r["t_stat"]), -4.0 / (1.0 / math.sqrt(3)), places=9)
        self.assertEqual(len(rows), 2 * 7)  # 2 densities x 7 metrics

    def test_safety_section_counts_collisions_and_goals(self):
        section = self.markdown.split("## Completion", 1)[1]
        row = next(line for line in section.splitlines()
                   if line.startswith("| dense | Trust-unaware"))
        cells = [c.strip() for c in row.strip("|").split("|")]
        self.assertEqual(cells[2:6], ["4", "4/4", "1", "1"])
        self.assertEqual(cells[6], "0.400 / 0.475")  # clearance 0.40..0.55

    def test_figures_written_and_missing_timeline_noted(self):
        figs = os.path.join(self.out, "figures")
        for name in ["weight_curves.png", "trajectories_sparse.png", "trajectories_dense.png",
                     "trajectory_3d_sparse.png", "trajectory_3d_dense.png",
                     "trust_over_time_sparse.png", "trust_over_time_dense.png"]:
            assertPng(self, os.path.join(figs, name))
        self.assertIn("dense_trust-aware_p4", self.markdown)
        self.assertIn("pilots 1, 2 of 3", self.markdown)  # --max-pilots 2


class DegradedInputTest(unittest.TestCase):

    def test_empty_flights_csv_exits_2_with_message(self):
        with tempfile.TemporaryDirectory() as tmp:
            with open(os.path.join(tmp, "flights.csv"), "w") as f:
                f.write(",".join(rd.FLIGHT_COLUMNS) + "\n")
            res = runScript("experiment_report.py", tmp)
            self.assertEqual(res.returncode, 2)
            self.assertIn("no flights", res.stderr)
            self.assertFalse(os.path.exists(os.path.join(tmp, "table3.md")))

    def test_missing_flights_csv_or_column_exits_2(self):
        with tempfile.TemporaryDirectory() as tmp:
            res = runScript("experiment_report.py", tmp)
            self.assertEqual(res.returncode, 2)
            self.assertIn("flights.csv", res.stderr)
            with open(os.path.join(tmp, "flights.csv"), "w") as f:
                f.write("forest,method,pilot\nsparse,trust-aware,1\n")
            res = runScript("experiment_report.py", tmp)
            self.assertEqual(res.returncode, 2)
            self.assertIn("distance_m", res.stderr)

    def test_no_timelines_skips_figures_with_note(self):
        with tempfile.TemporaryDirectory() as tmp:
            makeSyntheticOut(tmp, timelines=False)
            res = runScript("experiment_report.py", tmp, "--planner-config",
                            os.path.join(tmp, "absent.yaml"))
            self.assertEqual(res.returncode, 0, res.stderr)
            with open(os.path.join(tmp, "table3.md")) as f:
                md = f.read()
            self.assertIn("no timelines at all", md)
            self.assertIn("parameters from defaults", md)
            self.assertFalse(os.path.exists(os.path.join(tmp, "figures",
                                                         "trajectories_sparse.png")))
            assertPng(self, os.path.join(tmp, "figures", "weight_curves.png"))


class SharedForestTest(unittest.TestCase):

    def test_identical_forests_drawn_in_one_panel_with_all_pilots(self):
        # GIVEN every pilot of a density flew the same forest (forest.csv identical)
        import contextlib
        import io

        import experiment_report

        with tempfile.TemporaryDirectory() as tmp:
            makeSyntheticOut(tmp)
            for forest, pilots in PILOTS.items():
                for pilot in pilots:
                    for method in rd.METHODS:
                        writeForest(os.path.join(tmp, "flights", rd.flightDirName(
                            forest, method, pilot), "forest.csv"), seed=7)
            # WHEN the report runs (in-process)
            with contextlib.redirect_stdout(io.StringIO()):
                rc = experiment_report.main([tmp, "--max-pilots", "1"])
            # THEN one panel carries all pilots, --max-pilots notwithstanding
            self.assertEqual(rc, 0)
            with open(os.path.join(tmp, "table3.md")) as f:
                md = f.read()
            self.assertIn("trajectories_dense.png: all 4 pilots in one panel", md)
            assertPng(self, os.path.join(tmp, "figures", "trajectories_dense.png"))


class FlightReportTest(unittest.TestCase):

    def test_single_flight_plot_silent_exit_0(self):
        with tempfile.TemporaryDirectory() as tmp:
            m = metricsOf("dense", "trust-unaware", 2)
            with open(os.path.join(tmp, "metrics.json"), "w") as f:
                json.dump(m, f)
            writeForest(os.path.join(tmp, "forest.csv"), seed=3, count=40)
            writeTimeline(os.path.join(tmp, "timeline.csv"), 2, False, collision_at_s=12.0)
            res = runScript("flight_report.py", tmp)
            self.assertEqual(res.returncode, 0, res.stderr)
            self.assertEqual(res.stdout, "")
            assertPng(self, os.path.join(tmp, "trajectory.png"))
            os.remove(os.path.join(tmp, "trajectory.png"))
            res = runScript("flight_report.py", tmp, "--color", "trust")
            self.assertEqual(res.returncode, 0, res.stderr)
            assertPng(self, os.path.join(tmp, "trajectory.png"))

    def test_missing_timeline_exits_2(self):
        with tempfile.TemporaryDirectory() as tmp:
            res = runScript("flight_report.py", tmp)
            self.assertEqual(res.returncode, 2)
            self.assertIn("timeline.csv", res.stderr)


if __name__ == "__main__":
    unittest.main()
