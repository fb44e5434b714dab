#!/usr/bin/python3
"""`trustfly experiment --cluster tcp://...` with a scheduler and two workers on hosts of their own.

    test_experiment_hosts.py BUILD_DIR [TestCase ...]

Each host is a network namespace (tests/integration/experiment/dask_hosts.py, made with
orchestration/supervisor/netemu.py): `dask scheduler` on one, `dask worker --nthreads 1` on
each of two others, joined by veth pairs on a bridge, addresses 198.18.2.0/24 (test-only). The
driver runs on the scheduler's host. The flights are the real trustfly-mission (a copy behind a
wrapper that logs each flight's network namespace and shortens it with --goal-x), 12 sparse
ones (6 pilots x 2 methods).

    ClusterOnHostsMatchesLocalPoolTest  flights.csv of the cluster run is the local pool's
                                        (--jobs 2) but the planner timing columns; every
                                        cluster flight flew on a worker host, each worker flew

Needs root and `ip netns`; exits 77 (skipped) without them. Namespaces and processes are
removed in every outcome, and those a killed earlier run left behind at the start.
"""
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import dask_hosts  # noqa: E402
from test_experiment_cluster import (PY, TIMING_COLUMNS, TRUSTFLY, read_rows,  # noqa: E402
                                     summary, trustfly_env)

BUILD = None  # argv[1]
PREFIX = "dt"  # namespace names tfs<tag>-dt<pid>-<host>
GOAL_X_M = 15  # the sweep tests' goal line: a sparse flight of 3-6 s on a loaded 2-core machine
OPERATORS = 6  # 6 pilots x 2 methods = 12 flights


def make_build(tmp, mission_path):
    """tmp/build/services/mission/trustfly-mission: a wrapper that runs a copy of the mission
    binary; for a flight (a command line with --out) it first appends "NETNS flags" to
    tmp/invocations.log (NETNS: net:[inode] of the host it runs on) and adds --goal-x."""
    target_dir = os.path.join(tmp, "build", "services", "mission")
    os.makedirs(target_dir)
    real = os.path.join(tmp, "mission-under-test")
    shutil.copy2(mission_path, real)
    wrapper = os.path.join(target_dir, "trustfly-mission")
    with open(wrapper, "w") as f:
        f.write("#!/bin/sh\n"
                "case \"$*\" in *--out*)\n"
                f"  echo \"$(readlink /proc/$$/ns/net) $*\" >> '{tmp}/invocations.log'\n"
                f"  exec '{real}' \"$@\" --goal-x {GOAL_X_M};;\n"
                "esac\n"
                f"exec '{real}' \"$@\"\n")
    os.chmod(wrapper, 0o755)
    return os.path.join(tmp, "build")


def flight_hosts(tmp):
    """[(net namespace inode, flight flags without --out)] of every flight started."""
    rows = []
    try:
        with open(os.path.join(tmp, "invocations.log")) as f:
            for line in f:
                netns, _, flags = line.strip().partition(" ")
                words = flags.split()
                i = words.index("--out")
                del words[i:i + 2]
                rows.append((int(netns[len("net:["):-1]), " ".join(words)))
    except FileNotFoundError:
        pass
    return rows


def experiment(out, *args):
    return [PY, TRUSTFLY, "experiment", "--no-build", "--forests", "sparse", "--operators",
            str(OPERATORS), "--out", out, *args]


def finished(res):
    res.output = res.stdout.replace("\r", "\n") + res.stderr
    return res


class ClusterOnHostsMatchesLocalPoolTest(unittest.TestCase):
    def test_scheduler_and_two_workers_on_hosts_fly_the_local_pools_grid(self):
        mission = os.path.join(BUILD, "services", "mission", "trustfly-mission")
        if not os.access(mission, os.X_OK):
            self.fail(f"{mission} is not built")
        with tempfile.TemporaryDirectory() as tmp:
            # GIVEN the real mission binary, shortened to x = 15 m, and 12 sparse flights
            build = make_build(tmp, mission)
            env = trustfly_env(build)
            pool_out, cluster_out = os.path.join(tmp, "pool"), os.path.join(tmp, "cluster")
            t0 = time.monotonic()
            res = finished(subprocess.run(experiment(pool_out, "--jobs", "2"), env=env,
                                          capture_output=True, text=True, timeout=150))
            self.assertEqual(res.returncode, 0, res.output)
            self.assertEqual(summary(res), (2 * OPERATORS, 0, 0))
            print(f"local pool: {time.monotonic() - t0:.0f} s", flush=True)
            # WHEN a scheduler and two workers run on three hosts and the driver on the
            # scheduler's host flies the same grid there
            with dask_hosts.DaskHosts(PREFIX, 2, os.path.join(tmp, "hosts"), env) as hosts:
                print(f"hosts up: {time.monotonic() - t0:.0f} s ({hosts.address})", flush=True)
                inodes = hosts.netns_inodes()
                res = finished(subprocess.run(
                    hosts.wrap("sched", experiment(cluster_out, "--cluster", hosts.address)),
                    env=env, capture_output=True, text=True, timeout=150))
                logs = "\n".join(hosts.log_tail(r) for r in hosts.roles)
            print(f"cluster run and hosts down: {time.monotonic() - t0:.0f} s", flush=True)
            self.assertEqual(res.returncode, 0, res.output + "\n" + logs)
            self.assertIn(f"Dask scheduler {hosts.address}: 2 worker(s), 2 thread(s)",
                          res.output)
            self.assertEqual(summary(res), (2 * OPERATORS, 0, 0))
            # THEN flights.csv is the same in every column but the planner's wall-clock timing
            pool_rows = read_rows(os.path.join(pool_out, "flights.csv"))
            cluster_rows = read_rows(os.path.join(cluster_out, "flights.csv"))
            self.assertEqual(len(pool_rows), 2 * OPERATORS)
            self.assertNotIn("error", cluster_rows[0])  # the column of failed flights
            strip = lambda rows: [{k: v for k, v in r.items() if k not in TIMING_COLUMNS}
                                  for r in rows]
            self.assertEqual(strip(pool_rows), strip(cluster_rows))
            # and the pool flew here, the cluster on the worker hosts only, on both of them
            flights = flight_hosts(tmp)
            self.assertEqual(len(flights), 4 * OPERATORS)
            here = os.stat("/proc/self/ns/net").st_ino
            pool_hosts = [ino for ino, _ in flights[:2 * OPERATORS]]
            cluster_hosts = [inodes.get(ino, ino) for ino, _ in flights[2 * OPERATORS:]]
            self.assertEqual(set(pool_hosts), {here})
            self.assertEqual(set(cluster_hosts), {"w1", "w2"}, cluster_hosts)
            self.assertEqual(sorted(f for _, f in flights[:2 * OPERATORS]),
                             sorted(f for _, f in flights[2 * OPERATORS:]))


def main():
    global BUILD
    BUILD = os.path.abspath(sys.argv.pop(1))
    reason = "needs root (ip netns)" if os.geteuid() != 0 else dask_hosts.unavailable()
    if reason:
        print(f"SKIP: the Dask hosts test {reason}")
        sys.exit(77)
    # SIGTERM (ctest's timeout, Ctrl-C of a parent) unwinds like an error: the hosts go.
    signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum))
    removed = dask_hosts.remove_leftovers(PREFIX)
    if removed:
        print(f"removed what a killed earlier run left: {', '.join(removed)}")
    unittest.main()


if __name__ == "__main__":
    main()
