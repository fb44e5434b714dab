#!/usr/bin/python3
"""`trustfly experiment` on a Dask cluster and through the flight cache (orchestration/flights).

    test_experiment_cluster.py BUILD_DIR [TestCase ...]

Every run flies through a wrapper binary that logs each invocation (pid, parent pid, flags) and
then runs the mission: the real trustfly-mission (a copy, so a rebuild cannot change it
mid-test) or a stand-in that sleeps and writes metrics derived from its flags. Everything is
in a temporary folder; the Dask clusters are LocalClusters on 127.0.0.1.

    ClusterMatchesLocalPoolTest  local:2 gives the local pool's flights.csv (but the planner
                                 timing columns); a second identical run flies nothing
    ResumeTest                   a driver killed after its first results: the re-run flies only
                                 the missing flights; an entry without metrics.json is flown again
    WorkerLossTest               a worker killed mid-flight: the flight is flown again elsewhere
    FailedFlightTest             a flight that fails for good is a row with its error, the
                                 report skips its pair and says so, and the next run retries it
    BadOptionsTest               --cluster misuse: exit 2, nothing written; a worker whose
                                 binary or config differs is named and flies nothing
"""
import csv
import json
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
TIMING_COLUMNS = {"planner_cycle_ms_p50", "planner_cycle_ms_p99"}

# A stand-in mission: sleeps FAKE_SLEEP_S, then writes metrics.json (every flights.csv column,
# derived from the flags), timeline.csv and forest.csv. It exits 3 for the flight named
# "pilot,method" in the file FAKE_FAIL_FILE, when that exists.
FAKE_MISSION = r"""#!/usr/bin/python3
import json, os, sys, time
if "--help" in sys.argv:
    print("usage: fake trustfly-mission")
    sys.exit(0)
args = dict(zip(sys.argv[1::2], sys.argv[2::2]))
try:
    with open(os.environ["FAKE_FAIL_FILE"]) as f:
        fail = f.read().strip()
except (KeyError, OSError):
    fail = ""
if fail == f"{args['--pilot']},{args['--method']}":
    print("fake mission: this flight fails", flush=True)
    sys.exit(3)
time.sleep(float(os.environ.get("FAKE_SLEEP_S", "0")))
out = args["--out"]
os.makedirs(out, exist_ok=True)
aware = args["--method"] == "trust-aware"
pilot, seed = int(args["--pilot"]), int(args["--seed"])
m = {"forest": args["--forest"], "method": args["--method"], "pilot": pilot, "seed": seed,
     "reached_goal": True, "collisions": 0, "distance_m": 70.0 + pilot / 10,
     "duration_s": 50.0 - aware - pilot / 7, "avg_velocity_mps": 1.4, "jerk_integral": 40.0,
     "num_inputs": 40 - 2 * aware + pilot, "avg_trust": 0.7 + 0.1 * aware, "min_clearance_m": 0.5,
     "planner_cycle_ms_p50": 2.0, "planner_cycle_ms_p99": 5.0,
     "pilot_style": args["--pilot-style"],
     "pilot_trust_coupling": float(args["--pilot-trust-coupling"])}
with open(os.path.join(out, "metrics.json"), "w") as f:
    json.dump(m, f)
with open(os.path.join(out, "timeline.csv"), "w") as f:
    f.write("t_s,x_m,y_m,z_m,trust\n")
    for i in range(20):
        f.write(f"{i * 0.05},{i * 0.1},{pilot * 0.1},1.0,{0.7 + 0.1 * aware}\n")
with open(os.path.join(out, "forest.csv"), "w") as f:
    f.write("x_m,y_m,radius_m,height_m\n10,0,0.3,3\n")
"""


def make_build(tmp, mission_path=None, fake_env=None):
    """tmp/build/services/mission/trustfly-mission: a wrapper that appends "pid ppid flags" to
    tmp/invocations.log and runs the mission (a copy of mission_path, else the stand-in)."""
    build = os.path.join(tmp, "build")
    target_dir = os.path.join(build, "services", "mission")
    os.makedirs(target_dir)
    real = os.path.join(tmp, "mission-under-test")
    if mission_path:
        shutil.copy2(mission_path, real)
    else:
        with open(real, "w") as f:
            f.write(FAKE_MISSION)
        os.chmod(real, 0o755)
    exports = "".join(f"export {k}='{v}'\n" for k, v in (fake_env or {}).items())
    wrapper = os.path.join(target_dir, "trustfly-mission")
    with open(wrapper, "w") as f:
        f.write(f"#!/bin/sh\n{exports}"
                f"case \"$*\" in *--out*) echo \"$$ $PPID $*\" >> '{tmp}/invocations.log';; esac\n"
                f"exec '{real}' \"$@\"\n")
    os.chmod(wrapper, 0o755)
    return build


def flight_flags(text):
    """The flight's flags of a logged command line, without --out (a temporary folder per
    attempt)."""
    words = text.split()
    if "--out" in words:
        i = words.index("--out")
        del words[i:i + 2]
    return " ".join(words)


def invocations(tmp):
    """[(pid, ppid, flight flags)] of the flights the wrapper started."""
    try:
        with open(os.path.join(tmp, "invocations.log")) as f:
            return [(int(p), int(pp), flight_flags(rest)) for p, pp, rest in
                    (line.rstrip("\n").split(" ", 2) for line in f if line.strip())]
    except FileNotFoundError:
        return []


def trustfly_cmd(out, *args):
    return [PY, TRUSTFLY, "experiment", "--no-build", "--forests", "sparse", "--out", out,
            *args]


def trustfly_env(build):
    """The driver's environment; its workers' flight folders (TMPDIR) are in the test's
    folder too, so a flight orphaned by a killed worker leaves nothing behind."""
    tmp = os.path.dirname(build)
    os.makedirs(os.path.join(tmp, "worker-tmp"), exist_ok=True)
    return dict(os.environ, TRUSTFLY_BUILD_DIR=build, MPLBACKEND="Agg",
                PYTHONDONTWRITEBYTECODE="1", MPLCONFIGDIR=os.path.join(tmp, "mplconfig"),
                TMPDIR=os.path.join(tmp, "worker-tmp"))


def run_trustfly(build, out, *args, timeout=150):
    res = subprocess.run(trustfly_cmd(out, *args), env=trustfly_env(build), capture_output=True,
                         text=True, timeout=timeout)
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


def cache_entries(out):
    d = os.path.join(out, "cache")
    return sorted(n for n in os.listdir(d) if not n.startswith(".")) if os.path.isdir(d) else []


def wait_for(predicate, timeout_s, what):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")


class ClusterMatchesLocalPoolTest(unittest.TestCase):
    def test_local_cluster_equals_local_pool_and_rerun_flies_nothing(self):
        mission = os.path.join(BUILD, "services", "mission", "trustfly-mission")
        if not os.access(mission, os.X_OK):
            self.fail(f"{mission} is not built")
        with tempfile.TemporaryDirectory() as tmp:
            # GIVEN the real mission binary and the 4 flights of 2 pilots in the sparse forest
            build = make_build(tmp, mission)
            pool_out, cluster_out = os.path.join(tmp, "pool"), os.path.join(tmp, "cluster")
            # WHEN they fly on the local pool and on a LocalCluster of 2 workers
            res = run_trustfly(build, pool_out, "--operators", "2", "--jobs", "2")
            self.assertEqual(res.returncode, 0, res.output)
            self.assertEqual(summary(res), (4, 0, 0))
            res = run_trustfly(build, cluster_out, "--operators", "2", "--cluster", "local:2")
            self.assertEqual(res.returncode, 0, res.output)
            self.assertEqual(summary(res), (4, 0, 0))
            self.assertIn("LocalCluster of 2 worker process(es) on 127.0.0.1", res.output)
            self.assertEqual(len(invocations(tmp)), 8)
            # THEN flights.csv is the same in every column but the planner's wall-clock timing
            pool_rows = read_rows(os.path.join(pool_out, "flights.csv"))
            cluster_rows = read_rows(os.path.join(cluster_out, "flights.csv"))
            self.assertEqual(len(pool_rows), 4)
            self.assertNotIn("error", cluster_rows[0])  # the column of failed flights
            strip = lambda rows: [{k: v for k, v in r.items() if k not in TIMING_COLUMNS}
                                  for r in rows]
            self.assertEqual(strip(pool_rows), strip(cluster_rows))
            # and each flight folder has what the report reads
            for name in os.listdir(os.path.join(cluster_out, "flights")):
                for f in ("metrics.json", "timeline.csv", "forest.csv", "mission.log"):
                    self.assertTrue(os.path.isfile(os.path.join(cluster_out, "flights", name, f)),
                                    f"{name}/{f}")
            with open(os.path.join(cluster_out, "flights.csv"), "rb") as f:
                first = f.read()
            # WHEN the cluster run is repeated
            res = run_trustfly(build, cluster_out, "--operators", "2", "--cluster", "local:2")
            # THEN no flight is flown and flights.csv is byte for byte the same
            self.assertEqual(res.returncode, 0, res.output)
            self.assertEqual(summary(res), (0, 4, 0))
            self.assertEqual(len(invocations(tmp)), 8)
            with open(os.path.join(cluster_out, "flights.csv"), "rb") as f:
                self.assertEqual(f.read(), first)
            with open(os.path.join(cluster_out, "experiment.json")) as f:
                info = json.load(f)
            self.assertEqual((info["flown"], info["cached"], info["failed"]), (0, 4, 0))


class ResumeTest(unittest.TestCase):
    def test_killed_driver_resumes_with_the_missing_flights_only(self):
        with tempfile.TemporaryDirectory() as tmp:
            # GIVEN 8 flights of 1.5 s each, 2 at a time
            build = make_build(tmp, fake_env={"FAKE_SLEEP_S": "1.5"})
            out = os.path.join(tmp, "out")
            args = ("--operators", "4", "--jobs", "2")
            driver = subprocess.Popen(trustfly_cmd(out, *args), env=trustfly_env(build),
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            try:
                # WHEN the driver is killed (SIGKILL) once the first results are in the cache
                wait_for(lambda: len(cache_entries(out)) >= 2, 60, "two cached flights")
            finally:
                driver.kill()
                driver.wait()
            time.sleep(2.0)  # the flights in the air finish (orphaned; their results are lost)
            done = len(cache_entries(out))
            started = len(invocations(tmp))
            self.assertLess(done, 8, "the driver finished before it was killed")
            # THEN the same command flies only the flights missing from the cache
            res = run_trustfly(build, out, *args)
            self.assertEqual(res.returncode, 0, res.output)
            self.assertEqual(summary(res), (8 - done, done, 0))
            self.assertEqual(len(invocations(tmp)), started + 8 - done)
            rows = read_rows(os.path.join(out, "flights.csv"))
            self.assertEqual(len(rows), 8)
            self.assertEqual(len(cache_entries(out)), 8)
            # WHEN an entry has lost its metrics.json (a damaged cache), THEN that flight is
            # flown again and nothing else
            os.remove(os.path.join(out, "cache", cache_entries(out)[0], "metrics.json"))
            res = run_trustfly(build, out, *args)
            self.assertEqual(res.returncode, 0, res.output)
            self.assertEqual(summary(res), (1, 7, 0))
            self.assertEqual(read_rows(os.path.join(out, "flights.csv")), rows)


class WorkerLossTest(unittest.TestCase):
    def test_worker_killed_mid_flight_the_flight_is_retried(self):
        with tempfile.TemporaryDirectory() as tmp:
            # GIVEN 4 flights of 3 s each on a LocalCluster of 2 workers
            build = make_build(tmp, fake_env={"FAKE_SLEEP_S": "3"})
            out = os.path.join(tmp, "out")
            driver = subprocess.Popen(
                trustfly_cmd(out, "--operators", "2", "--cluster", "local:2"),
                env=trustfly_env(build), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                text=True)
            try:
                # WHEN the worker process running the first flight is killed (SIGKILL) mid-flight
                pid, worker, flags = wait_for(lambda: (invocations(tmp) or [None])[0], 90,
                                              "the first flight")
                with open(f"/proc/{worker}/stat") as f:
                    parent = int(f.read().rsplit(")", 1)[1].split()[1])
                with open(f"/proc/{parent}/stat") as f:  # the worker's nanny is in the driver
                    grandparent = int(f.read().rsplit(")", 1)[1].split()[1])
                self.assertIn(driver.pid, (parent, grandparent),
                              "the flight's parent is not a worker of this driver")
                os.kill(worker, signal.SIGKILL)
                output, _ = driver.communicate(timeout=150)
            finally:
                if driver.poll() is None:
                    driver.kill()
                    driver.wait()
            output = output.replace("\r", "\n")
            # THEN the grid completes, with the lost flight flown again
            self.assertEqual(driver.returncode, 0, output)
            rows = read_rows(os.path.join(out, "flights.csv"))
            self.assertEqual(len(rows), 4)
            self.assertTrue(all("error" not in r and r["distance_m"] for r in rows), rows)
            flights = [f for _, _, f in invocations(tmp)]
            self.assertEqual(len(set(flights)), 4)
            self.assertGreaterEqual(flights.count(flags), 2, "the lost flight was not retried")


class FailedFlightTest(unittest.TestCase):
    def test_failed_flight_is_kept_reported_and_retried_next_time(self):
        with tempfile.TemporaryDirectory() as tmp:
            # GIVEN 4 flights of which pilot 2's trust-aware one exits 3
            fail_file = os.path.join(tmp, "fail.txt")
            with open(fail_file, "w") as f:
                f.write("2,trust-aware")
            build = make_build(tmp, fake_env={"FAKE_FAIL_FILE": fail_file})
            out = os.path.join(tmp, "out")
            res = run_trustfly(build, out, "--operators", "2", "--jobs", "2")
            # THEN the run fails (exit 1) and says which flight and why
            self.assertEqual(res.returncode, 1, res.output)
            self.assertEqual(summary(res), (3, 0, 1))
            self.assertIn("failed: sparse_trust-aware_p2_s2: trustfly-mission exit code 3",
                          res.output)
            # flights.csv keeps it: its identity and error, no metrics
            rows = {(r["method"], r["pilot"]): r
                    for r in read_rows(os.path.join(out, "flights.csv"))}
            self.assertEqual(len(rows), 4)
            bad = rows[("trust-aware", "2")]
            self.assertIn("exit code 3", bad["error"])
            self.assertIn("this flight fails", bad["error"])
            self.assertEqual((bad["seed"], bad["pilot_style"]), ("2", "gap"))
            self.assertEqual(bad["distance_m"], "")
            self.assertEqual([r["error"] for r in rows.values()].count(""), 3)
            # the report skips the incomplete pair explicitly and lists the failed flight
            with open(os.path.join(out, "table3.md")) as f:
                table = f.read()
            self.assertIn("Skipped 1 incomplete pair(s)", table)
            self.assertIn("- sparse: pilot/seed 2/2 (trust-aware failed: trustfly-mission exit "
                          "code 3", table)
            self.assertIn("## Failed flights", table)
            paired = [r for r in read_rows(os.path.join(out, "paired_differences.csv"))
                      if r["metric"] == "num_inputs"]
            self.assertEqual([r["n"] for r in paired], ["1"])
            with open(os.path.join(out, "experiment.json")) as f:
                info = json.load(f)
            self.assertEqual(info["failed_flights"][0]["flight"], "sparse_trust-aware_p2_s2")
            # WHEN the cause is gone, THEN the next run flies the failed flight only (failures
            # are not cached)
            os.remove(fail_file)
            res = run_trustfly(build, out, "--operators", "2", "--jobs", "2")
            self.assertEqual(res.returncode, 0, res.output)
            self.assertEqual(summary(res), (1, 3, 0))
            rows = read_rows(os.path.join(out, "flights.csv"))
            self.assertEqual(len(rows), 4)
            self.assertTrue(all("error" not in r and r["distance_m"] for r in rows), rows)


class BadOptionsTest(unittest.TestCase):
    def test_cluster_misuse_exits_2_before_writing(self):
        with tempfile.TemporaryDirectory() as tmp:
            build = make_build(tmp)
            out = os.path.join(tmp, "out")
            for args, message in (
                    (["--cluster", "local:2", "--distributed"], "cannot be combined"),
                    (["--cluster", "local:0"], "must be in 1..256"),
                    (["--cluster", "localhost:8786"], "is not local:N or tcp://HOST:PORT"),
                    (["--cluster", "local:2", "--jobs", "2"], "--jobs sizes the local pool"),
                    (["--retries", "-1"], "--retries must be at least 0")):
                res = run_trustfly(build, out, *args, timeout=60)
                self.assertEqual(res.returncode, 2, f"{args}: {res.output}")
                self.assertIn(message, res.output, args)
            self.assertFalse(os.path.exists(out))
            self.assertEqual(invocations(tmp), [])

    def test_worker_build_check_names_the_differing_file(self):
        sys.path.insert(0, os.path.join(ROOT, "orchestration"))
        from flights import task
        with tempfile.TemporaryDirectory() as tmp:
            # GIVEN a binary and a config file, hashed as the driver does
            build = make_build(tmp)
            binary = os.path.join(build, "services", "mission", "trustfly-mission")
            config = os.path.join(tmp, "root", "a.yaml")
            os.makedirs(os.path.dirname(config))
            with open(config, "w") as f:
                f.write("x: 1\n")
            spec = {"binary": binary, "binary_sha256": task.sha256_file(binary),
                    "root": os.path.dirname(config),
                    "configs": {"a.yaml": task.sha256_file(config)}}
            self.assertIsNone(task.check_build(spec))
            # WHEN the worker's config or binary differs, THEN the check names it
            with open(config, "w") as f:
                f.write("x: 2\n")
            self.assertIn(f"{config} differs", task.check_build(spec))
            spec["binary_sha256"] = "0" * 64
            self.assertIn("is not the driver's build", task.check_build(spec))
            with self.assertRaises(task.WorkerMismatch):
                task.fly(dict(spec, args=[], name="x"))


if __name__ == "__main__":
    BUILD = os.path.abspath(sys.argv.pop(1))
    unittest.main()
