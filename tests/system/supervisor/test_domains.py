#!/usr/bin/env python3
"""Fast checks of the per-mission DDS domain lock (orchestration/supervisor/domains.py), no DDS:
simultaneous allocations get different domains, the lock of a dead pid is taken over, a held
domain given explicitly is refused naming its holder (the module, `fly --domain`,
`ROS_DOMAIN_ID=N fly`, `up --domain`), services of a run dir left without a lock count as a
mission, bound discovery ports are skipped, and `up` holds the lock exactly while it runs.
Every lock lives in a private TRUSTFLY_DOMAIN_LOCK_DIR, so real missions are never touched."""
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(HERE)))
sys.path.insert(0, os.path.join(ROOT, "orchestration"))

from supervisor import domains  # noqa: E402
from supervisor import runner  # noqa: E402

TRUSTFLY = os.path.join(ROOT, "orchestration", "trustfly")
FAKE = os.path.join(HERE, "fake_service.py")
PY = sys.executable

# A child that takes a domain (allocate, or acquire with argv[2]) and holds it until its stdin
# closes; it prints the domain once held. Start-up is synchronised on a file (all at once).
HOLDER = r"""
import json, os, sys, time
sys.path.insert(0, sys.argv[1])
from supervisor import domains
go = sys.argv[3]
while not os.path.exists(go):
    time.sleep(0.001)
info = domains.mission_info("fly", "sparse forest, trust-aware, pilot synthetic:1, seed 1",
                            run_dir=sys.argv[4], params={"forest": "sparse"})
if sys.argv[2] == "auto":
    lease = domains.allocate(info, missions={}, ports=set())
else:
    lease = domains.acquire(int(sys.argv[2]), info, missions={})
print(lease.domain, flush=True)
sys.stdin.read()
"""


class LockDir(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="tf-domains-test-")
        self.dir = os.path.join(self.tmp.name, "locks")
        self.env_before = os.environ.get("TRUSTFLY_DOMAIN_LOCK_DIR")
        os.environ["TRUSTFLY_DOMAIN_LOCK_DIR"] = self.dir
        self.children = []

    def tearDown(self):
        for p in self.children:
            if p.poll() is None:
                p.kill()
            p.wait()
            for f in (p.stdin, p.stdout):
                if f:
                    f.close()
        if self.env_before is None:
            os.environ.pop("TRUSTFLY_DOMAIN_LOCK_DIR", None)
        else:
            os.environ["TRUSTFLY_DOMAIN_LOCK_DIR"] = self.env_before
        self.tmp.cleanup()

    def holder(self, domain="auto", go=None, run_dir="/tmp/run-a"):
        go = go or os.path.join(self.tmp.name, "go-now")
        if not os.path.exists(go) and go.endswith("go-now"):
            open(go, "w").close()
        p = subprocess.Popen([PY, "-c", HOLDER, os.path.join(ROOT, "orchestration"),
                              str(domain), go, run_dir],
                             stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        self.children.append(p)
        return p

    @staticmethod
    def held_domain(p):
        line = p.stdout.readline()
        if not line:
            raise AssertionError(f"holder exited {p.wait()} without a domain")
        return int(line)

    def mission(self, text="test"):
        return domains.mission_info("fly", text, run_dir=self.tmp.name)


class Allocation(LockDir):
    def test_simultaneous_allocations_get_different_domains(self):
        # GIVEN 8 processes released at the same instant WHEN each allocates THEN all differ
        go = os.path.join(self.tmp.name, "go")
        procs = [self.holder("auto", go) for _ in range(8)]
        time.sleep(0.3)                      # every child waits on the file
        open(go, "w").close()
        got = [self.held_domain(p) for p in procs]
        self.assertEqual(len(set(got)), 8, got)
        self.assertEqual(sorted(got), list(domains.AUTO_DOMAINS[:8]), got)
        # and a ninth (this process) gets yet another one
        with domains.allocate(self.mission(), missions={}, ports=set()) as lease:
            self.assertNotIn(lease.domain, got)

    def test_in_process_allocations_differ_and_free_on_release(self):
        a = domains.allocate(self.mission("a"), missions={}, ports=set())
        b = domains.allocate(self.mission("b"), missions={}, ports=set())
        self.assertNotEqual(a.domain, b.domain)
        first = a.domain
        a.release()
        c = domains.allocate(self.mission("c"), missions={}, ports=set())
        self.assertEqual(c.domain, first)           # released: free again
        b.release()
        c.release()

    def test_domains_are_in_range_and_avoid_the_test_suites_fixed_ones(self):
        fixed = {0, 61, 92, 110, 111, 112, 113, 114, 120, 121, 122, 123, 124, 125} | set(
            range(60, 65)) | set(range(150, 230))
        self.assertFalse(fixed & set(domains.AUTO_DOMAINS))
        self.assertTrue(all(0 <= d <= domains.MAX_DOMAIN == 232 for d in domains.AUTO_DOMAINS))
        self.assertEqual(domains.ranges_text(domains.AUTO_DOMAINS), "30-59, 126-149")
        with self.assertRaises(ValueError):
            domains.check_domain(233)
        with self.assertRaises(ValueError):
            domains.check_domain("x", "ROS_DOMAIN_ID")

    def test_no_free_domain_is_an_error_naming_the_range(self):
        held = [domains.acquire(d, self.mission(), missions={}) for d in (30, 31)]
        with self.assertRaises(domains.NoFreeDomain) as cm:
            domains.allocate(self.mission(), missions={}, ports=set(), candidates=(30, 31))
        self.assertIn("30-31", str(cm.exception))
        self.assertIn("--domain N", str(cm.exception))
        for lease in held:
            lease.release()

    def test_bound_discovery_ports_are_skipped(self):
        # GIVEN a UDP socket on the metatraffic port of participant 0 of domain 1 (any DDS
        # participant of this machine on that domain) WHEN allocating THEN 1 is skipped
        # (domains 1 and 2: no mission of a concurrently running test binds their ports)
        port = 7400 + 250 * 1 + 10
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            s.close()
            self.skipTest(f"port {port} is in use")
        try:
            self.assertIn(port, domains.bound_udp_ports())
            self.assertIn(port, domains.participant_ports(1))
            with domains.allocate(self.mission(), missions={}, candidates=(1, 2)) as lease:
                self.assertEqual(lease.domain, 2)
        finally:
            s.close()


class Reclaim(LockDir):
    def test_lock_of_a_killed_holder_is_taken_over(self):
        # GIVEN a holder of domain 40 killed with SIGKILL (its lock file still names it)
        p = self.holder(40)
        self.assertEqual(self.held_domain(p), 40)
        dead_pid = p.pid
        self.assertEqual(domains.holder(40)["pid"], dead_pid)
        os.kill(p.pid, signal.SIGKILL)
        p.wait()
        with open(domains.lock_path(40)) as f:
            self.assertEqual(json.load(f)["pid"], dead_pid)
        # WHEN the domain is asked for THEN it is taken over and the file names the new holder
        lease = domains.acquire(40, self.mission("new"), missions={})
        with open(domains.lock_path(40)) as f:
            doc = json.load(f)
        self.assertEqual((doc["pid"], doc["description"], doc["domain"]), (os.getpid(), "new", 40))
        lease.release()

    def test_leftover_file_of_a_dead_pid_is_reclaimed_by_allocate(self):
        os.makedirs(self.dir, exist_ok=True)
        with open(domains.lock_path(30), "w") as f:
            json.dump({"pid": 999999999, "kind": "fly", "description": "long gone"}, f)
        self.assertIsNone(domains.holder(30))
        with domains.allocate(self.mission(), missions={}, ports=set()) as lease:
            self.assertEqual(lease.domain, 30)


class Refusal(LockDir):
    def test_held_domain_is_refused_naming_the_holder(self):
        p = self.holder(41, run_dir="/tmp/run-of-the-holder")
        self.assertEqual(self.held_domain(p), 41)
        with self.assertRaises(domains.DomainBusy) as cm:
            domains.acquire(41, self.mission(), missions={})
        msg = cm.exception.message("--domain 30 (30 is free now)")
        for text in (f"pid {p.pid}", "fly: sparse forest, trust-aware, pilot synthetic:1, seed 1",
                     "started 20", "run dir /tmp/run-of-the-holder",
                     "ROS_DOMAIN_ID=41 ros2 topic list", "--domain 30"):
            self.assertIn(text, msg)
        # allocate never hands it out
        with domains.allocate(self.mission(), missions={}, ports=set(),
                              candidates=(41, 42)) as lease:
            self.assertEqual(lease.domain, 42)

    def fly(self, *args, env=None):
        out = os.path.join(self.tmp.name, "refused-fly")
        t0 = time.monotonic()
        r = subprocess.run([PY, TRUSTFLY, "fly", "--no-build", "--forest", "sparse", "--out", out]
                           + list(args), capture_output=True, text=True, timeout=60,
                           env=dict(os.environ, **(env or {})))
        return r.returncode, r.stdout + r.stderr, time.monotonic() - t0, out

    def test_fly_on_a_held_domain_exits_2_at_once(self):
        p = self.holder(43, run_dir="/tmp/run-of-the-holder")
        self.assertEqual(self.held_domain(p), 43)
        env = {k: v for k, v in os.environ.items() if k != "ROS_DOMAIN_ID"}
        for how, args, extra in (("--domain ", ["--domain", "43"], {}),
                                 ("ROS_DOMAIN_ID=", [], {"ROS_DOMAIN_ID": "43"})):
            rc, out, wall, out_dir = self.fly(*args, env=dict(env, **extra))
            self.assertEqual(rc, 2, f"{how}:\n{out}")
            self.assertLess(wall, 20.0, out)
            self.assertIn("DDS domain 43 is held by a running trustfly mission", out)
            self.assertIn(f"pid {p.pid}", out)
            self.assertIn("run dir /tmp/run-of-the-holder", out)
            self.assertIn("ROS_DOMAIN_ID=43 ros2 topic list", out)
            self.assertRegex(out, how + r"\d+ \(\d+ is free now\)")
            self.assertFalse(os.path.exists(out_dir), "a refused fly made its report folder")
        self.assertIn("unset ROS_DOMAIN_ID and fly picks a free domain", out)

    def test_fly_refuses_a_bad_domain(self):
        rc, out, _, _ = self.fly("--domain", "233")
        self.assertEqual(rc, 2, out)
        self.assertIn("--domain 233 is outside [0, 232]", out)

    def test_services_of_a_run_dir_without_lock_count_as_a_mission(self):
        # GIVEN a "trustfly-sim" (sleep under that name) in a run dir, on domain 44, no lock
        run_dir = os.path.join(self.tmp.name, "orphaned-run")
        os.makedirs(run_dir)
        with open(os.path.join(run_dir, "supervisor.json"), "w") as f:
            json.dump({"pid": 999999999, "started_at": time.time() - 5,
                       "launch": {"name": "mission", "params": {"forest": "sparse"}}}, f)
        exe = os.path.join(self.tmp.name, "trustfly-sim")
        os.symlink("/bin/sleep", exe)
        p = subprocess.Popen([exe, "60"], cwd=run_dir, env=dict(os.environ, ROS_DOMAIN_ID="44"))
        self.children.append(p)
        table = domains.running_missions()
        for _ in range(50):
            if table.get(44):
                break
            time.sleep(0.02)
            table = domains.running_missions()
        self.assertEqual([s["pid"] for s in table[44][0]["services"]], [p.pid], table)
        # WHEN the domain is asked for THEN it is refused, naming the services and `down`
        with self.assertRaises(domains.DomainBusy) as cm:
            domains.acquire(44, self.mission())
        msg = cm.exception.message()
        self.assertIn(f"trustfly-sim (pid {p.pid})", msg)
        self.assertIn("its supervisor is gone", msg)
        self.assertIn(f"orchestration/trustfly down --run-dir {run_dir}", msg)
        self.assertIsNone(domains.holder(44))        # the lock itself was never taken
        with domains.allocate(self.mission(), ports=set(), candidates=(44, 45)) as lease:
            self.assertEqual(lease.domain, 45)


class SupervisorHoldsTheLock(LockDir):
    def launch(self, name):
        path = os.path.join(self.tmp.name, f"{name}.yaml")
        with open(path, "w") as f:
            json.dump({"name": name, "status_period_s": 0.05, "services": [
                {"name": "a", "executable": PY, "args": [FAKE, "--mode", "ready"]}]}, f)
        return path

    def cli(self, *args, timeout=30):
        r = subprocess.run([PY, TRUSTFLY] + list(args), capture_output=True, text=True,
                           timeout=timeout)
        return r.returncode, r.stdout + r.stderr

    def test_up_holds_its_domain_while_it_runs(self):
        run_a = os.path.join(self.tmp.name, "run-a")
        rc, out = self.cli("up", self.launch("first"), "--run-dir", run_a, "--domain", "46",
                           "--detach")
        self.assertEqual(rc, 0, out)
        try:
            with open(os.path.join(run_a, "supervisor.pid")) as f:
                sup_pid = int(f.read())
            h = domains.holder(46)
            self.assertEqual((h["pid"], h["kind"], h["run_dir"]), (sup_pid, "up", run_a), h)
            with open(os.path.join(run_a, "supervisor.json")) as f:
                doc = json.load(f)
            self.assertEqual((doc["domain_id"], doc["domain_source"], doc["domain_lock"]),
                             (46, "--domain", domains.lock_path(46)))
            # a second `up` on the same domain (another run dir) is refused with exit 2
            run_b = os.path.join(self.tmp.name, "run-b")
            t0 = time.monotonic()
            rc, out = self.cli("up", self.launch("second"), "--run-dir", run_b, "--domain", "46")
            self.assertEqual(rc, runner.EXIT_USAGE, out)
            self.assertLess(time.monotonic() - t0, 20.0)
            self.assertIn("DDS domain 46 is held by a running trustfly mission", out)
            self.assertIn(f"pid {sup_pid} (up: launch file", out)
            self.assertIn(f"run dir {run_a}", out)
            self.assertRegex(out, r"`up --domain \d+` \(\d+ is free now\)")
            self.assertFalse(os.path.exists(os.path.join(run_b, "supervisor.json")))
            self.assertFalse(os.path.exists(os.path.join(run_b, "supervisor.pid")))
            # the same run dir is still "busy" (exit 5), checked before the domain
            rc, out = self.cli("up", self.launch("first"), "--run-dir", run_a, "--domain", "46")
            self.assertEqual(rc, runner.EXIT_BUSY, out)
        finally:
            rc, out = self.cli("down", "--run-dir", run_a)
        self.assertEqual(rc, 0, out)
        self.assertIsNone(domains.holder(46))       # released when the supervisor ended


if __name__ == "__main__":
    unittest.main(verbosity=2)
