#!/usr/bin/python3
"""Unit tests of orchestration/report: statistics, Table 3, diagnostics, sensitivity, figures,
CLIs (experiment_report.py, flight_report.py, `trustfly experiment`).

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
                                          rd.flightDirName(forest, method, pilot, m["seed"]))
                    os.makedirs(folder, exist_ok=True)
                    with open(os.path.join(folder, "metrics.json"), "w") as mf:
                        json.dump(m, mf)
                    writeForest(os.path.join(folder, "forest.csv"), seed=m["seed"])
                    name = rd.flightDirName(forest, method, pilot, m["seed"])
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
        makeSyntheticOut(cls.out, skip_timelines={"dense_trust-aware_p4_s104"})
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
        self.assertEqual(len(rows), 2 * 9)  # 2 densities x 9 metrics
        # bootstrap of d = 1, 2, 3, 4: resample means are k/4; P(mean <= 1.25) = 5/256 < 2.5 %
        # < P(mean <= 1.5) = 15/256, so the percentile CI is [1.5, 3.5]; unaware = 50 for all,
        # so the relative change is 2 d % -> [3 %, 7 %]
        r = rows[("dense", "duration_s")]
        self.assertEqual((r["pilot_style"], float(r["pilot_trust_coupling"])), ("gap", 1.0))
        self.assertAlmostEqual(float(r["boot_ci95_low"]), 1.5, places=12)
        self.assertAlmostEqual(float(r["boot_ci95_high"]), 3.5, places=12)
        self.assertAlmostEqual(float(r["boot_rel_ci95_low_pct"]), 3.0, places=9)
        self.assertAlmostEqual(float(r["boot_rel_ci95_high_pct"]), 7.0, places=9)

    def test_one_cell_has_no_sensitivity_section_and_single_layout(self):
        self.assertNotIn("Sensitivity", self.markdown)
        self.assertNotIn("## Pilot style", self.markdown)
        self.assertIn("## Diagnostics", self.markdown)
        self.assertFalse(any(n.startswith("sensitivity_")
                             for n in os.listdir(os.path.join(self.out, "figures"))))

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
        self.assertIn("dense_trust-aware_p4_s104", self.markdown)
        self.assertIn("pilot/seed 1/101, 2/102 of 3", self.markdown)  # --max-pilots 2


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
                            forest, method, pilot, 100 + pilot), "forest.csv"), seed=7)
            # WHEN the report runs (in-process)
            with contextlib.redirect_stdout(io.StringIO()):
                rc = experiment_report.main([tmp, "--max-pilots", "1"])
            # THEN one panel carries all pilots, --max-pilots notwithstanding
            self.assertEqual(rc, 0)
            with open(os.path.join(tmp, "table3.md")) as f:
                md = f.read()
            self.assertIn("trajectories_dense.png: all 4 pilot/seed pairs in one panel", md)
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


# ---- flights.csv with every column, for the cell / pairing / sensitivity tests ---------------


def fullRow(**values):
    """A flights.csv row with every FLIGHT_COLUMNS key: neutral defaults, then `values`."""
    row = {c: 0.0 for c in rd.FLIGHT_COLUMNS}
    row.update({"forest": "dense", "method": "trust-aware", "pilot": 1, "seed": 1,
                "reached_goal": 1, "collisions": 0, "distance_m": 70.0, "duration_s": 50.0,
                "avg_velocity_mps": 1.4, "jerk_integral": 40.0, "num_inputs": 40,
                "avg_trust": 0.7, "min_clearance_m": 0.5, "planner_cycle_ms_p50": 2.0,
                "planner_cycle_ms_p99": 5.0, "pilot_style": "gap", "pilot_trust_coupling": 1.0,
                "avg_clearance_m": 1.0, "avg_intent_distance_m": 0.3})
    row.update(values)
    return row


def writeFlightsCsv(out_dir, rows, columns=None):
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "flights.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns or rd.FLIGHT_COLUMNS, extrasaction="ignore")
        w.writeheader()
        for row in rows:
            w.writerow(row)


def readCsvRows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def runReportInProcess(out_dir, *args):
    import contextlib
    import io

    import experiment_report

    with contextlib.redirect_stdout(io.StringIO()):
        return experiment_report.main([out_dir, *args])


class BootstrapTest(unittest.TestCase):

    def test_constant_differences_give_zero_width_interval_at_the_constant(self):
        # GIVEN aware - unaware = 2.5 for every pair with unaware = 5: every resample has mean
        # difference 2.5 and relative change +50 %
        low, high, rel_low, rel_high = rs.bootstrapPaired([7.5] * 12, [5.0] * 12)
        self.assertAlmostEqual(low, 2.5, places=12)
        self.assertAlmostEqual(high, 2.5, places=12)
        self.assertAlmostEqual(rel_low, 50.0, places=10)
        self.assertAlmostEqual(rel_high, 50.0, places=10)

    def test_two_pairs_known_percentiles(self):
        # GIVEN d = 0, 1: resample means are 0, 0.5, 1 with P = 1/4, 1/2, 1/4, so the 2.5 %
        # quantile is 0 and the 97.5 % one is 1 (each end has ~2500 of the 10 000 resamples)
        low, high, _, _ = rs.bootstrapPaired([10.0, 11.0], [10.0, 10.0])
        self.assertEqual((low, high), (0.0, 1.0))

    def test_large_normal_sample_approaches_mean_pm_1_96_se(self):
        # GIVEN 400 N(2, 3^2) differences; the bootstrap distribution of the mean is ~normal
        # with sd = s / sqrt(n), so the CI -> mean +- 1.96 s / sqrt(n)
        rng = np.random.default_rng(12345)
        d = rng.normal(2.0, 3.0, 400)
        half = 1.96 * d.std(ddof=1) / math.sqrt(d.size)
        low, high, _, _ = rs.bootstrapPaired(d + 10.0, np.full(d.size, 10.0))
        # THEN within 5 % of the half width (Monte-Carlo error of the 2.5 % quantile with
        # 10 000 resamples is ~1.5 %; skewness of the sample adds a little)
        self.assertAlmostEqual(low, d.mean() - half, delta=0.05 * half)
        self.assertAlmostEqual(high, d.mean() + half, delta=0.05 * half)

    def test_deterministic_with_the_seed_and_different_with_another(self):
        a = [3.1, 4.0, 5.2, 6.3, 2.2, 4.4]
        u = [2.0, 2.5, 2.2, 2.4, 2.9, 3.0]
        self.assertEqual(rs.bootstrapPaired(a, u), rs.bootstrapPaired(a, u))
        self.assertEqual(rs.pairedSummary(a, u)["boot_low"], rs.pairedSummary(a, u)["boot_low"])
        self.assertNotEqual(rs.bootstrapPaired(a, u, seed=1), rs.bootstrapPaired(a, u, seed=2))
        self.assertEqual(rs.bootstrapPaired(a, u, seed=rs.BOOTSTRAP_SEED), rs.bootstrapPaired(a, u))

    def test_degenerate_inputs(self):
        self.assertTrue(all(math.isnan(v) for v in rs.bootstrapPaired([], [])))
        # mean unaware = 0 in every resample: relative change undefined
        low, high, rel_low, rel_high = rs.bootstrapPaired([1.0, 2.0], [0.0, 0.0])
        self.assertEqual((low, high), (1.0, 2.0))
        self.assertTrue(math.isnan(rel_low) and math.isnan(rel_high))
        # pairedSummary drops non-finite pairs before the bootstrap
        res = rs.pairedSummary([1.0, float("nan"), 3.0], [0.0, 0.0, 2.0])
        self.assertEqual(res["n"], 2)
        self.assertAlmostEqual(res["boot_low"], 1.0)
        self.assertAlmostEqual(res["boot_high"], 1.0)


class PairingTest(unittest.TestCase):
    """Pairs are (pilot, seed) within a (pilot style, coupling) cell."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.out = cls.tmp.name
        rows = []
        # GIVEN pilots 1, 2 with two forests each (seeds p and p + 100): aware - unaware
        # duration = 1, 2, 3, 4 in the gap cell, 10, 20, 30, 40 in the assistive cell
        for style, scale in (("gap", 1.0), ("assistive", 10.0)):
            for k, (pilot, seed) in enumerate([(1, 1), (1, 101), (2, 2), (2, 102)]):
                common = dict(forest="dense", pilot=pilot, seed=seed, pilot_style=style)
                rows.append(fullRow(method="trust-unaware", duration_s=50.0,
                                    trust_decided_share=0.0, lambda_o_coverage=0.0, **common))
                rows.append(fullRow(method="trust-aware", duration_s=50.0 + scale * (k + 1),
                                    trust_decided_share=0.1 * (k + 1), lambda_o_coverage=0.4,
                                    avg_safety=0.8 + 0.02 * k, **common))
        # and pilot 3 flew only trust-aware (no pair)
        rows.append(fullRow(method="trust-aware", pilot=3, seed=3, duration_s=99.0,
                            trust_decided_share=0.5, lambda_o_coverage=0.4, avg_safety=0.86))
        writeFlightsCsv(cls.out, rows)
        cls.rc = runReportInProcess(cls.out, "--no-figures")
        with open(os.path.join(cls.out, "table3.md")) as f:
            cls.markdown = f.read()
        cls.paired = {(r["pilot_style"], r["forest"], r["metric"]): r
                      for r in readCsvRows(os.path.join(cls.out, "paired_differences.csv"))}

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_flight_dir_names(self):
        self.assertEqual(rd.flightDirName("dense", "trust-aware", 3, 203),
                         "dense_trust-aware_p3_s203")
        self.assertEqual(rd.flightDirName("dense", "trust-aware", 3, 203, "gap", 1.0),
                         "dense_trust-aware_p3_s203")
        self.assertEqual(rd.flightDirName("sparse", "trust-unaware", 1, 1, "assistive", 0.5),
                         "sparse_trust-unaware_p1_s1_assistive_c0.5")
        self.assertEqual(rd.flightDirName("sparse", "trust-unaware", 1, 1, "gap", 0.0),
                         "sparse_trust-unaware_p1_s1_c0")
        self.assertEqual(rd.flightDirName("sparse", "trust-unaware", 1, 1, "gap", 3),
                         "sparse_trust-unaware_p1_s1_c3")

    def test_pairs_are_pilot_and_seed(self):
        self.assertEqual(self.rc, 0)
        r = self.paired[("gap", "dense", "duration_s")]
        # THEN 4 pairs (not 2 pilots), d = 1, 2, 3, 4: t = 3.873, exact Wilcoxon p = 2/16
        self.assertEqual(int(r["n"]), 4)
        self.assertAlmostEqual(float(r["mean_diff"]), 2.5)
        self.assertAlmostEqual(float(r["t_stat"]), 2.5 / (math.sqrt(5.0 / 3.0) / 2.0), places=9)
        self.assertAlmostEqual(float(r["wilcoxon_pvalue"]), 0.125, places=12)
        self.assertIn("Paired (pilot, seed) per density: pilot style gap, trust coupling 1: "
                      "dense 4", self.markdown)

    def test_cells_do_not_mix(self):
        r = self.paired[("assistive", "dense", "duration_s")]
        self.assertEqual(int(r["n"]), 4)
        self.assertAlmostEqual(float(r["mean_diff"]), 25.0)
        self.assertEqual(len(self.paired), 2 * len(
            __import__("experiment_report").PAIRED_CSV_METRICS))

    def test_one_section_per_cell_in_style_order(self):
        gap = self.markdown.index("## Pilot style gap, trust coupling 1")
        assistive = self.markdown.index("## Pilot style assistive, trust coupling 1")
        self.assertLess(gap, assistive)
        self.assertEqual(self.markdown.count("### Ours (Table 3 layout)"), 2)
        self.assertEqual(self.markdown.count("## Paper ("), 1)
        self.assertNotIn("Sensitivity", self.markdown)  # one coupling only

    def test_diagnostics_table_and_trust_decides_line(self):
        gap = self.markdown.split("## Pilot style gap", 1)[1].split("## Pilot style assistive")[0]
        diag = gap.split("### Diagnostics", 1)[1]
        row = next(l for l in diag.splitlines() if l.startswith("| Safety factor S |"))
        # unaware 0 x 4; aware 0.80, 0.82, 0.84, 0.86 + pilot 3's 0.86: mean 0.836, sd 0.0261
        cells = [c.strip() for c in row.strip("|").split("|")]
        self.assertEqual(cells[1:], ["0.000 ± 0.000", "0.836 ± 0.026"])
        # trust decided 0.1, 0.2, 0.3, 0.4 and 0.5 (pilot 3): mean 30 %, min 10 %, max 50 %
        self.assertIn("- **dense**: trust decided the selected candidate in 30.0 % of the "
                      "planning cycles (mean of 5 flights; min 10.0 %, max 50.0 %); λ_o "
                      "coverage 0.400 of Λ_o (mean).", gap)
        diag_rows = {(r["pilot_style"], r["method"]): r
                     for r in readCsvRows(os.path.join(self.out, "diagnostics.csv"))}
        self.assertEqual(int(diag_rows[("gap", "trust-aware")]["flights"]), 5)
        self.assertAlmostEqual(float(diag_rows[("gap", "trust-aware")]["avg_safety_mean"]), 0.836)


class OldFlightsCsvTest(unittest.TestCase):

    def test_old_header_reads_defaults_and_nan_and_report_runs(self):
        with tempfile.TemporaryDirectory() as tmp:
            # GIVEN a flights.csv with only the required columns and the short folder names
            rows = [fullRow(method=m, pilot=p, seed=p, num_inputs=40 - (m == "trust-aware") * p)
                    for p in (1, 2, 3) for m in rd.METHODS]
            writeFlightsCsv(tmp, rows, columns=rd.REQUIRED_FLIGHT_COLUMNS)
            for r in rows:
                folder = os.path.join(tmp, "flights", f"dense_{r['method']}_p{r['pilot']}")
                os.makedirs(folder)
                writeTimeline(os.path.join(folder, "timeline.csv"), r["pilot"],
                              r["method"] == "trust-aware", duration_s=5.0)
            # WHEN read
            loaded = rd.loadFlights(os.path.join(tmp, "flights.csv"))
            # THEN identity defaults, diagnostics NaN
            self.assertEqual({r["pilot_style"] for r in loaded}, {"gap"})
            self.assertEqual({r["pilot_trust_coupling"] for r in loaded}, {1.0})
            self.assertTrue(all(math.isnan(r[c]) for r in loaded for c in rd.DIAGNOSTIC_COLUMNS))
            self.assertEqual(rd.findFlightDir(os.path.join(tmp, "flights"), loaded[0]),
                             os.path.join(tmp, "flights", "dense_trust-unaware_p1"))
            # and the report runs, pairs 3 pilots, finds the timelines in the short folders
            rc = runReportInProcess(tmp, "--max-pilots", "1")
            self.assertEqual(rc, 0)
            paired = {r["metric"]: r
                      for r in readCsvRows(os.path.join(tmp, "paired_differences.csv"))}
            self.assertEqual(int(paired["num_inputs"]["n"]), 3)
            self.assertAlmostEqual(float(paired["num_inputs"]["mean_diff"]), -2.0)
            self.assertEqual(int(paired["avg_intent_distance_m"]["n"]), 0)
            with open(os.path.join(tmp, "table3.md")) as f:
                md = f.read()
            self.assertIn("trust_decided_share not recorded", md)
            self.assertNotIn("no timeline", md)
            assertPng(self, os.path.join(tmp, "figures", "trajectories_dense.png"))


class SensitivityTest(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.out = cls.tmp.name
        rows = []
        # GIVEN couplings 0, 1, 3 and pilots 1..3 (seed = pilot) in two densities; the paired
        # inputs difference of pilot i at coupling c is -(2c + i - 1) (dense) and -(c + i - 1)
        # (sparse): d = a, a - 1, a - 2 with a = -2c (dense). Resampled means of 3: the min
        # a - 2 and max a have P = 1/27 = 3.7 % > 2.5 % each, so the CI is [a - 2, a].
        for forest, slope in (("sparse", 1.0), ("dense", 2.0)):
            for c in (0.0, 1.0, 3.0):
                for pilot in (1, 2, 3):
                    common = dict(forest=forest, pilot=pilot, seed=pilot, pilot_trust_coupling=c)
                    rows.append(fullRow(method="trust-unaware", num_inputs=50, **common))
                    rows.append(fullRow(method="trust-aware",
                                        num_inputs=int(50 - slope * c - (pilot - 1)), **common))
        writeFlightsCsv(cls.out, rows)
        cls.rc = runReportInProcess(cls.out)
        with open(os.path.join(cls.out, "table3.md")) as f:
            cls.markdown = f.read()

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_sensitivity_table_rows(self):
        self.assertEqual(self.rc, 0)
        section = self.markdown.split("## Sensitivity to the pilot's trust coupling", 1)[1]
        block = section.split("**Num. Inputs**", 1)[1].split("\n**", 1)[0]
        self.assertIn("| Pilot style | Density | coupling 0 | coupling 1 | coupling 3 |", block)
        self.assertIn("| gap | dense | -1.00 [-2.00, 0.00] (n 3) | -3.00 [-4.00, -2.00] (n 3) | "
                      "-7.00 [-8.00, -6.00] (n 3) |", block)
        self.assertIn("| gap | sparse | -1.00 [-2.00, 0.00] (n 3) | -2.00 [-3.00, -1.00] (n 3) | "
                      "-4.00 [-5.00, -3.00] (n 3) |", block)
        for key in ("Duration (s)", "Avg. Trust", "Jerk Integral (m²/s⁵)", "Avg. clearance (m)"):
            self.assertIn(f"**{key}**", section)

    def test_one_section_per_coupling_and_figures(self):
        for c in ("0", "1", "3"):
            self.assertIn(f"## Pilot style gap, trust coupling {c}\n", self.markdown)
        for key in ("num_inputs", "duration_s", "avg_trust", "jerk_integral", "avg_clearance_m"):
            assertPng(self, os.path.join(self.out, "figures", f"sensitivity_{key}.png"))
        rows = readCsvRows(os.path.join(self.out, "paired_differences.csv"))
        dense = {float(r["pilot_trust_coupling"]): r for r in rows
                 if r["forest"] == "dense" and r["metric"] == "num_inputs"}
        self.assertEqual(sorted(dense), [0.0, 1.0, 3.0])
        self.assertAlmostEqual(float(dense[3.0]["boot_ci95_low"]), -8.0)
        self.assertAlmostEqual(float(dense[3.0]["boot_ci95_high"]), -6.0)


TRUSTFLY = os.path.join(ROOT, "orchestration", "trustfly")

# A stand-in for trustfly-mission: parses the flags, records them, writes metrics.json with
# every METRIC_KEYS key (avg_trust_spread null for trust-unaware, as the runner writes it).
FAKE_MISSION = r"""#!{python}
import json, os, sys
args = dict(zip(sys.argv[1::2], sys.argv[2::2]))
out = args["--out"]
os.makedirs(out, exist_ok=True)
aware = args["--method"] == "trust-aware"
pilot, seed = int(args["--pilot"]), int(args["--seed"])
coupling = float(args["--pilot-trust-coupling"])
m = {{"forest": args["--forest"], "method": args["--method"], "pilot": pilot, "seed": seed,
     "reached_goal": True, "collisions": 0, "distance_m": 70.0, "duration_s": 50.0 - aware,
     "avg_velocity_mps": 1.4, "jerk_integral": 40.0, "num_inputs": 40 - aware * (1 + coupling),
     "avg_trust": 0.7 + 0.1 * aware, "min_clearance_m": 0.5, "planner_cycle_ms_p50": 2.0,
     "planner_cycle_ms_p99": 5.0, "pilot_style": args["--pilot-style"],
     "pilot_trust_coupling": coupling, "avg_trust_spread": 0.02 if aware else None}}
for k in ["avg_pilot_trust", "avg_safety", "avg_visibility", "avg_performance",
          "avg_capability", "avg_lambda_t", "avg_lambda_o", "lambda_o_coverage",
          "avg_safety_distance_m", "trust_decided_share", "obstacle_active_share",
          "avg_clearance_m", "clearance_p10_m", "avg_intent_distance_m"]:
    m[k] = 0.5
with open(os.path.join(out, "metrics.json"), "w") as f:
    json.dump(m, f)
with open(os.path.join(out, "argv.txt"), "w") as f:
    f.write(" ".join(sys.argv[1:]))
"""


class ExperimentCliTest(unittest.TestCase):

    def runTrustfly(self, *args, build_dir=None):
        env = dict(os.environ, MPLBACKEND="Agg", PYTHONDONTWRITEBYTECODE="1")
        env.setdefault("MPLCONFIGDIR", tempfile.mkdtemp(prefix="mpl-"))
        if build_dir:
            env["TRUSTFLY_BUILD_DIR"] = build_dir
        return subprocess.run([sys.executable, TRUSTFLY, "experiment", *args],
                              capture_output=True, text=True, env=env, timeout=180)

    def test_report_on_missing_folder_exits_2(self):
        with tempfile.TemporaryDirectory() as tmp:
            res = self.runTrustfly("--report", os.path.join(tmp, "absent"))
            self.assertEqual(res.returncode, 2, res.stdout + res.stderr)
            self.assertIn("flights.csv not found", res.stdout + res.stderr)
            res = self.runTrustfly("--report", tmp)  # a folder without flights.csv
            self.assertEqual(res.returncode, 2)

    def test_bad_factor_values_exit_2(self):
        with tempfile.TemporaryDirectory() as tmp:
            for args in (["--seeds", "0"], ["--pilot-styles", "bold"], ["--couplings", "-1"],
                         ["--couplings", "x"], ["--distributed", "--couplings", "0,1"]):
                res = self.runTrustfly("--no-build", "--out", tmp, *args)
                self.assertEqual(res.returncode, 2, f"{args}: {res.stdout}{res.stderr}")
            self.assertEqual(os.listdir(tmp), [])  # rejected before anything is written

    def test_grid_folders_flights_csv_experiment_json_and_report(self):
        with tempfile.TemporaryDirectory() as tmp:
            # GIVEN a stand-in trustfly-mission in a build tree of its own
            build = os.path.join(tmp, "build")
            mission = os.path.join(build, "services", "mission", "trustfly-mission")
            os.makedirs(os.path.dirname(mission))
            with open(mission, "w") as f:
                f.write(FAKE_MISSION.format(python=sys.executable))
            os.chmod(mission, 0o755)
            out = os.path.join(tmp, "out")
            # WHEN 2 pilots x 2 seeds x couplings 0, 1 x 2 methods fly in the sparse forest
            res = self.runTrustfly("--no-build", "--operators", "2", "--forests", "sparse",
                                   "--seeds", "2", "--couplings", "0,1", "--jobs", "2", "--out",
                                   out, build_dir=build)
            self.assertEqual(res.returncode, 0, res.stdout + res.stderr)
            # THEN the folders follow flightDirName, seeds p and p + 100
            expected = {rd.flightDirName("sparse", m, p, s, "gap", c)
                        for m in rd.METHODS for p in (1, 2) for s in (p, p + 100)
                        for c in (0.0, 1.0)}
            self.assertEqual(set(os.listdir(os.path.join(out, "flights"))), expected)
            self.assertIn("sparse_trust-aware_p2_s102_c0", expected)
            with open(os.path.join(out, "flights", "sparse_trust-aware_p2_s102_c0",
                                   "argv.txt")) as f:
                argv = f.read().split()
            self.assertEqual(argv[argv.index("--seed") + 1], "102")
            self.assertEqual(argv[argv.index("--pilot-style") + 1], "gap")
            self.assertEqual(argv[argv.index("--pilot-trust-coupling") + 1], "0")
            # flights.csv has every column, the null read back as NaN
            with open(os.path.join(out, "flights.csv")) as f:
                self.assertEqual(next(csv.reader(f)), rd.FLIGHT_COLUMNS)
            rows = rd.loadFlights(os.path.join(out, "flights.csv"))
            self.assertEqual(len(rows), 16)
            self.assertTrue(all(math.isnan(r["avg_trust_spread"]) for r in rows
                                if r["method"] == "trust-unaware"))
            with open(os.path.join(out, "experiment.json")) as f:
                info = json.load(f)
            self.assertEqual((info["flights"], info["completed"], info["failed"]), (16, 16, 0))
            self.assertEqual(info["factors"]["seeds"], {"1": [1, 101], "2": [2, 102]})
            self.assertEqual(info["factors"]["pilot_trust_couplings"], [0.0, 1.0])
            self.assertEqual([c["flights"] for c in info["cells"]], [8, 8])
            self.assertGreaterEqual(info["wall_time_s"], 0.0)
            # the report pairs the 4 (pilot, seed) per coupling: inputs d = -(1 + c)
            paired = {(float(r["pilot_trust_coupling"]), r["metric"]): r
                      for r in readCsvRows(os.path.join(out, "paired_differences.csv"))}
            self.assertEqual(int(paired[(0.0, "num_inputs")]["n"]), 4)
            self.assertAlmostEqual(float(paired[(1.0, "num_inputs")]["mean_diff"]), -2.0)
            with open(os.path.join(out, "table3.md")) as f:
                self.assertIn("## Sensitivity to the pilot's trust coupling", f.read())
            # and --report rebuilds it from flights.csv alone
            os.remove(os.path.join(out, "table3.md"))
            res = self.runTrustfly("--report", out)
            self.assertEqual(res.returncode, 0, res.stdout + res.stderr)
            self.assertTrue(os.path.isfile(os.path.join(out, "table3.md")))


if __name__ == "__main__":
    unittest.main()
