#!/usr/bin/python3
"""`trustfly sweep` and `trustfly-mission --check-config` (orchestration/flights/sweep.py;
docs/cluster.md, "Sweeps").

    test_sweep.py BUILD_DIR [TestCase ...]

The sweeps fly through a wrapper binary that logs each flight (pid, parent pid, flags) and
runs a copy of the real trustfly-mission (so a rebuild cannot change it mid-test); it exits 3
for flights whose flags contain FAIL_MATCH when that is set. Everything is in a temporary
folder. Flights are short: the goal line at x = 15 m (`goal_x_m`, trustfly-mission --goal-x).

    CheckConfigTest   --check-config: exit 0 and the six config files; --set and
                      --write-config give a valid root; a bad key, type, range, index or flag
                      exits 2 with one line naming it, and nothing is flown or written
    BadSweepTest      an unknown key, a wrong type, an empty list, an out-of-range value and
                      the sweep file's own schema errors: exit 2 naming the key or field,
                      before any flight and without writing the output folder
    ResumeTest        a subset sweep fills the cache; the full sweep, killed after a flight,
                      resumes on a LocalCluster flying only the missing flights; a repeated run
                      flies none; results.csv has the swept column, sweep.md and figures exist
    FailedFlightTest  a flight that fails is a row of results.csv with its error, listed in
                      sweep.md; the sweep exits 1 and the next run flies it again
"""
import csv
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(
    __file__)))))
TRUSTFLY = os.path.join(ROOT, "orchestration", "trustfly")
PY = "/usr/bin/python3"
BUILD = None  # argv[1]
KEY = "planner.selection.trust_weight"
CONFIG_FILES = [
    "simulator/config/simulator.yaml",
    "services/perception/config/perception.yaml",
    "services/trust/config/trust.yaml",
    "services/planner/config/planner.yaml",
    "services/operator/config/pilots.yaml",
    "services/mission/config/mission.yaml",
]


def mission_binary():
    path = os.path.join(BUILD, "services", "mission", "trustfly-mission")
    if not os.access(path, os.X_OK):
        raise AssertionError(f"{path} is not built")
    return path


def make_build(tmp):
    """tmp/build/services/mission/trustfly-mission: a wrapper that appends "pid ppid flags" of
    each flight (a call with --out) to tmp/invocations.log and runs a copy of the real binary;
    with FAIL_MATCH set, a flight whose flags contain it exits 3 instead."""
    build = os.path.join(tmp, "build")
    target_dir = os.path.join(build, "services", "mission")
    os.makedirs(target_dir)
    real = os.path.join(tmp, "mission-under-test")
    shutil.copy2(mission_binary(), real)
    wrapper = os.path.join(target_dir, "trustfly-mission")
    with open(wrapper, "w") as f:
        f.write("#!/bin/sh\n"
                "case \"$*\" in *--out*)\n"
                f"  echo \"$$ $PPID $*\" >> '{tmp}/invocations.log'\n"
                "  if [ -n \"$FAIL_MATCH\" ]; then case \"$* \" in *\"$FAIL_MATCH\"*)\n"
                "    echo \"this flight fails\"; exit 3;; esac; fi;;\n"
                "esac\n"
                f"exec '{real}' \"$@\"\n")
    os.chmod(wrapper, 0o755)
    return build


def flight_flags(text):
    """A logged command line without --out and --root (temporary folders per attempt)."""
    words = text.split()
    for flag in ("--out", "--root"):
        if flag in words:
            i = words.index(flag)
            del words[i:i + 2]
    return " ".join(words)


def invocations(tmp):
    """[flight flags] of the flights the wrapper started."""
    try:
        with open(os.path.join(tmp, "invocations.log")) as f:
            return [flight_flags(line.split(" ", 2)[2]) for line in f if line.strip()]
    except FileNotFoundError:
        return []


def write_sweep(tmp, name, body):
    path = os.path.join(tmp, f"{name}.yaml")
    with open(path, "w") as f:
        f.write(body)
    return path


def tiny_sweep(values, pilots="[1]", methods="[trust-aware, trust-unaware]"):
    return (f"name: tiny\nparameters:\n  {KEY}: [{', '.join(values)}]\nforests: [sparse]\n"
            f"pilots: {pilots}\nseeds: 1\nmethods: {methods}\ngoal_x_m: 15\n")


def trustfly_env(build, **extra):
    tmp = os.path.dirname(build)
    os.makedirs(os.path.join(tmp, "worker-tmp"), exist_ok=True)
    return dict(os.environ, TRUSTFLY_BUILD_DIR=build, MPLBACKEND="Agg",
                PYTHONDONTWRITEBYTECODE="1", MPLCONFIGDIR=os.path.join(tmp, "mplconfig"),
                TMPDIR=os.path.join(tmp, "worker-tmp"), **extra)


def sweep_cmd(sweep, out, *args):
    return [PY, TRUSTFLY, "sweep", sweep, "--no-build", "--out", out, *args]


def run_sweep(build, sweep, out, *args, timeout=120, env=None):
    res = subprocess.run(sweep_cmd(sweep, out, *args), env=env or trustfly_env(build),
                         capture_output=True, text=True, timeout=timeout)
    res.output = res.stdout.replace("\r", "\n") + res.stderr
    return res


def summary(res):
    """(flown, cached, failed) from the driver's summary line."""
    for line in res.output.splitlines():
        if " flown, " in line and " from the cache, " in line:
            words = line.split(": ", 1)[1].replace(",", "").split()
            return int(words[0]), int(words[2]), int(words[6])
    raise AssertionError("no summary line in:\n" + res.output)


def read_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def cache_entries(cache):
    return sorted(n for n in os.listdir(cache) if not n.startswith(".")) \
        if os.path.isdir(cache) else []


def wait_for(predicate, timeout_s, what):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")


class CheckConfigTest(unittest.TestCase):
    def check(self, *args):
        return subprocess.run([mission_binary(), "--root", ROOT, "--check-config", *args],
                              capture_output=True, text=True, timeout=30)

    def test_valid_configuration_lists_the_config_files(self):
        # GIVEN the repository's configuration WHEN it is checked without overrides
        res = self.check()
        # THEN it exits 0 and lists the six files it read, relative to the root
        self.assertEqual(res.returncode, 0, res.stderr)
        self.assertEqual(res.stdout.split(), CONFIG_FILES)
        self.assertEqual(res.stderr, "")

    def test_overrides_write_an_effective_root(self):
        with tempfile.TemporaryDirectory() as tmp:
            # GIVEN two valid overrides, one of them a pilot profile's entry
            eff = os.path.join(tmp, "eff")
            res = self.check("--set", f"{KEY}=5", "--set", "pilots[2].cruise_speed_mps=1.5",
                             "--write-config", eff, "--out", os.path.join(tmp, "out"))
            # THEN they check, the effective files are written and nothing is flown
            self.assertEqual(res.returncode, 0, res.stderr)
            self.assertEqual(res.stdout.split(), CONFIG_FILES)
            self.assertFalse(os.path.exists(os.path.join(tmp, "out")))
            import yaml
            with open(os.path.join(eff, "services/planner/config/planner.yaml")) as f:
                self.assertEqual(yaml.safe_load(f)["planner"]["selection"]["trust_weight"], 5)
            with open(os.path.join(eff, "services/operator/config/pilots.yaml")) as f:
                self.assertEqual(yaml.safe_load(f)["pilots"][2]["cruise_speed_mps"], 1.5)
            # and the files no override names are the root's, byte for byte
            for rel in ("simulator/config/simulator.yaml", "services/trust/config/trust.yaml"):
                with open(os.path.join(eff, rel), "rb") as a, open(os.path.join(ROOT, rel),
                                                                   "rb") as b:
                    self.assertEqual(a.read(), b.read(), rel)
            # and the effective folder is a valid root of its own
            res = subprocess.run([mission_binary(), "--root", eff, "--check-config"],
                                 capture_output=True, text=True, timeout=30)
            self.assertEqual(res.returncode, 0, res.stderr)

    def test_bad_key_value_or_flag_exits_2_with_one_line_naming_it(self):
        cases = [
            (["--set", "planner.selection.trust_wieght=1"], "planner.selection.trust_wieght"),
            (["--set", f"{KEY}=abc"], f"{KEY}: 'abc' is not a number"),
            (["--set", f"{KEY}=-1"], f"{KEY}: value -1 is out of range"),
            (["--set", "trust.sampling.window_samples=2.5"], "trust.sampling.window_samples"),
            (["--set", "plannr.selection.trust_weight=1"], "plannr.selection.trust_weight"),
            (["--set", "pilots.cruise_speed_mps=1"], "pilots[INDEX]"),
            (["--set", "pilots[99].cruise_speed_mps=1"], "index 99 is out of range"),
            (["--set", "planner.mode.x=1"], "planner.mode is a value"),
            (["--set", "mission.timeout_s"], "expected KEY=VALUE"),
            (["--set", "planner.trust_weights.trust_low=0.95"], "trust_low"),
            (["--pilot", "16"], "--pilot 16"),
            (["--forest", "thick"], "--forest"),
            (["--pilot-trust-coupling", "11"], "--pilot-trust-coupling"),
        ]
        with tempfile.TemporaryDirectory() as tmp:
            for args, named in cases:
                with self.subTest(args=args):
                    eff = os.path.join(tmp, "eff")
                    res = self.check(*args, "--write-config", eff)
                    self.assertEqual(res.returncode, 2, res.stdout + res.stderr)
                    self.assertEqual(res.stdout, "")
                    lines = res.stderr.strip().splitlines()
                    self.assertEqual(len(lines), 1, res.stderr)
                    self.assertIn(named, lines[0])
                    self.assertFalse(os.path.exists(eff), "a rejected configuration was written")

    def test_overrides_need_check_config(self):
        # GIVEN --set on a flight WHEN it starts THEN it is refused before flying
        with tempfile.TemporaryDirectory() as tmp:
            res = subprocess.run([mission_binary(), "--root", ROOT, "--set", f"{KEY}=5",
                                  "--out", os.path.join(tmp, "out")],
                                 capture_output=True, text=True, timeout=30)
            self.assertEqual(res.returncode, 2)
            self.assertIn("--set needs --check-config", res.stderr)
            self.assertFalse(os.path.exists(os.path.join(tmp, "out")))


class BadSweepTest(unittest.TestCase):
    def test_bad_sweep_files_exit_2_naming_the_key_before_any_flight(self):
        ok = f"parameters:\n  {KEY}: [1, 2]\nforests: [sparse]\npilots: [1]\n"
        cases = [
            ("unknown_key", "parameters:\n  planner.selection.trust_wieght: [1, 2]\n",
             "planner.selection.trust_wieght"),
            ("wrong_type", f"parameters:\n  {KEY}: [1, abc]\n", f"{KEY}: 'abc' is not a number"),
            ("empty_list", f"parameters:\n  {KEY}: []\n", f"{KEY}: the list of values is empty"),
            ("out_of_range", f"parameters:\n  {KEY}: [1, -5]\n",
             f"{KEY}: value -5 is out of range"),
            ("bad_set", ok + "set: {mission.timeout_s: 0.5}\n", "mission.timeout_s"),
            ("unknown_field", ok + "seed: 3\n", "unknown field 'seed'"),
            ("seeds_zero", ok + "seeds: 0\n", "seeds: expected a positive integer"),
            ("seeds_not_int", ok + "seeds: two\n", "seeds: expected a positive integer"),
            ("bad_forest", f"parameters:\n  {KEY}: [1]\nforests: [sparse, thick]\n",
             "forests: 'thick' is not one of sparse, medium, dense"),
            ("coupling", ok + "pilot_trust_couplings: [1, 12]\n", "pilot_trust_couplings"),
        ]
        with tempfile.TemporaryDirectory() as tmp:
            build = make_build(tmp)
            for name, body, named in cases:
                with self.subTest(case=name):
                    out = os.path.join(tmp, f"out-{name}")
                    res = run_sweep(build, write_sweep(tmp, name, body), out, timeout=60)
                    self.assertEqual(res.returncode, 2, res.output)
                    self.assertIn(named, res.output)
                    self.assertIn(f"{name}.yaml", res.output)
                    self.assertFalse(os.path.exists(out), "the output folder was written")
            self.assertEqual(invocations(tmp), [], "a flight started")


class ResumeTest(unittest.TestCase):
    def test_interrupted_sweep_flies_only_the_missing_flights(self):
        with tempfile.TemporaryDirectory() as tmp:
            build = make_build(tmp)
            cache = os.path.join(tmp, "cache")
            out = os.path.join(tmp, "out")
            # GIVEN the cache holds a subset: the flights of the first value
            res = run_sweep(build, write_sweep(tmp, "subset", tiny_sweep(["0"])),
                            os.path.join(tmp, "subset-out"), "--cache", cache, "--jobs", "2",
                            "--no-report")
            self.assertEqual(res.returncode, 0, res.output)
            self.assertEqual(summary(res), (2, 0, 0))
            self.assertEqual(len(cache_entries(cache)), 2)
            # WHEN the full sweep (2 values) is killed after its first flight has finished
            full = write_sweep(tmp, "full", tiny_sweep(["0", "8"]))
            driver = subprocess.Popen(sweep_cmd(full, out, "--cache", cache, "--jobs", "1"),
                                      env=trustfly_env(build), stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL, start_new_session=True)
            try:
                wait_for(lambda: len(cache_entries(cache)) >= 3, 60, "a flight of the new value")
            finally:
                os.killpg(driver.pid, signal.SIGKILL)
                driver.wait()
            stored = len(cache_entries(cache))
            self.assertLess(stored, 4, "every flight finished before the kill")
            count_before = len(invocations(tmp))
            # THEN the resumed sweep (on a LocalCluster) flies only the missing flights
            res = run_sweep(build, full, out, "--cache", cache, "--cluster", "local:2")
            self.assertEqual(res.returncode, 0, res.output)
            self.assertEqual(summary(res), (4 - stored, stored, 0))
            self.assertEqual(len(invocations(tmp)) - count_before, 4 - stored)
            # and results.csv has one row per flight with the swept key as a column
            rows = read_rows(os.path.join(out, "results.csv"))
            self.assertEqual(len(rows), 4)
            self.assertEqual(list(rows[0])[0], KEY)
            self.assertEqual(sorted({r[KEY] for r in rows}), ["0", "8"])
            self.assertEqual({r["error"] for r in rows}, {""})
            self.assertEqual({r["reached_goal"] for r in rows}, {"1"})
            for r in rows:
                self.assertTrue(os.path.isfile(os.path.join(out, "flights", r["flight"],
                                                            "metrics.json")), r["flight"])
            # the value reached the flights: the trust-unaware flights are the same for both
            # values (w_T is 0 without trust), and each value has its own effective config
            unaware = [r for r in rows if r["method"] == "trust-unaware"]
            self.assertEqual(unaware[0]["duration_s"], unaware[1]["duration_s"])
            import yaml
            for value in (0, 8):
                with open(os.path.join(out, "configs", f"{KEY}={value}", "services", "planner",
                                       "config", "planner.yaml")) as f:
                    self.assertEqual(yaml.safe_load(f)["planner"]["selection"]["trust_weight"],
                                     value)
            with open(os.path.join(out, "sweep.md")) as f:
                md = f.read()
            self.assertIn("## Method effect", md)
            self.assertTrue(os.path.isfile(os.path.join(
                out, "figures", f"duration_s_vs_{KEY}.png")))
            # WHEN the same sweep runs again THEN it flies nothing
            count = len(invocations(tmp))
            res = run_sweep(build, full, out, "--cache", cache, "--no-report")
            self.assertEqual(res.returncode, 0, res.output)
            self.assertEqual(summary(res), (0, 4, 0))
            self.assertEqual(len(invocations(tmp)), count)
            self.assertEqual(read_rows(os.path.join(out, "results.csv")), rows)


class FailedFlightTest(unittest.TestCase):
    def test_failed_flight_is_a_row_with_its_error_and_is_flown_again(self):
        with tempfile.TemporaryDirectory() as tmp:
            build = make_build(tmp)
            out = os.path.join(tmp, "out")
            sweep = write_sweep(tmp, "fails", tiny_sweep(["2"], pilots="[1, 2]",
                                                         methods="[trust-aware]"))
            env = trustfly_env(build, FAIL_MATCH="--pilot 2 ")
            # GIVEN pilot 2's flight fails WHEN the sweep runs
            res = run_sweep(build, sweep, out, "--jobs", "2", env=env)
            # THEN it exits 1, and the failed flight is a row with its error
            self.assertEqual(res.returncode, 1, res.output)
            self.assertEqual(summary(res), (1, 0, 1))
            rows = {r["pilot"]: r for r in read_rows(os.path.join(out, "results.csv"))}
            self.assertEqual(rows["1"]["error"], "")
            self.assertIn("exit code 3", rows["2"]["error"])
            self.assertEqual(rows["2"][KEY], "2")
            self.assertEqual(rows["2"]["duration_s"], "")
            with open(os.path.join(out, "sweep.md")) as f:
                md = f.read()
            self.assertIn("## Failed flights", md)
            self.assertIn("sparse_trust-aware_p2_s2", md)
            # and the next run flies only the failed flight again
            res = run_sweep(build, sweep, out, "--no-report", env=env)
            self.assertEqual(res.returncode, 1, res.output)
            self.assertEqual(summary(res), (0, 1, 1))


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit("usage: test_sweep.py BUILD_DIR [TestCase ...]")
    BUILD = os.path.abspath(sys.argv.pop(1))
    unittest.main(argv=[sys.argv[0]] + sys.argv[1:], verbosity=2)
