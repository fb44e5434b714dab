#!/usr/bin/env python3
"""Fast checks of the supervisor (orchestration/supervisor), no DDS: launch file validation
(each error names its key), substitution, back-off, the generated participant profiles, and
whole `up` / `status` / `down` runs over fake_service.py (start order, readiness, restart,
budget, no restart on exit 2, signals, grace, timeout, --detach, a busy run dir)."""
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
import unittest
import xml.etree.ElementTree as ET

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(HERE)))
sys.path.insert(0, os.path.join(ROOT, "orchestration"))

from supervisor import launch as lf  # noqa: E402
from supervisor import netemu  # noqa: E402
from supervisor import runner  # noqa: E402

TRUSTFLY = os.path.join(ROOT, "orchestration", "trustfly")
FAKE = os.path.join(HERE, "fake_service.py")
PY = sys.executable


def fake(name, mode, **extra):
    svc = {"name": name, "executable": PY, "args": [FAKE, "--mode", mode] +
           [str(x) for kv in extra.pop("fake_args", {}).items() for x in (f"--{kv[0]}", kv[1])]}
    svc.update(extra)
    return svc


class Tmp(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="tf-sup-test-")
        self.dir = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def write(self, doc, name="t.yaml"):
        path = os.path.join(self.dir, name)
        with open(path, "w") as f:
            f.write(doc if isinstance(doc, str) else json.dumps(doc))  # JSON is YAML
        return path

    def load(self, doc, **kw):
        return lf.load(self.write(doc), kw.get("overrides"),
                       {"run_dir": self.dir, "root": ROOT, "build": "/b"})

    def assertLaunchError(self, doc, *fragments):
        with self.assertRaises(lf.LaunchError) as cm:
            self.load(doc)
        for f in fragments:
            self.assertIn(f, str(cm.exception))
        return str(cm.exception)


class LaunchValidation(Tmp):
    """GIVEN a launch file with one mistake WHEN it is loaded THEN the error names the key."""
    ok = {"services": [{"name": "a", "executable": "/bin/true"}]}

    def test_minimal_file_loads_with_defaults(self):
        launch = self.load(self.ok)
        self.assertEqual(launch.name, "t")
        self.assertEqual(launch.services[0].restart.budget, 3)
        self.assertEqual(launch.services[0].restart.no_restart_exit_codes, (2,))
        self.assertIsNone(launch.domain_id)

    def test_unknown_top_level_key(self):
        self.assertLaunchError({**self.ok, "servces": []}, "servces", "unknown key")

    def test_unknown_service_key(self):
        self.assertLaunchError({"services": [{"name": "a", "executable": "x", "arg": []}]},
                               "services[0].arg", "unknown key")

    def test_unknown_nested_keys(self):
        self.assertLaunchError({"services": [{"name": "a", "executable": "x",
                                              "ready": {"matchd": []}}]},
                               "services[0] (a).ready.matchd", "unknown key")
        self.assertLaunchError({**self.ok, "restart": {"budgt": 1}}, "restart.budgt")

    def test_missing_fields(self):
        self.assertLaunchError({"name": "x"}, "services", "missing")
        self.assertLaunchError({"services": [{"name": "a"}]}, "services[0].executable", "missing")
        self.assertLaunchError({"services": [{"executable": "x"}]}, "services[0].name", "missing")
        self.assertLaunchError("", "the file is empty")

    def test_bad_types(self):
        self.assertLaunchError({"services": [{"name": "a", "executable": "x",
                                              "restart": {"budget": "three"}}]},
                               "services[0] (a).restart.budget", "integer")
        self.assertLaunchError({"services": [{"name": "a", "executable": "x", "args": "-v"}]},
                               "services[0] (a).args", "list")
        self.assertLaunchError({"services": [{"name": "a", "executable": "x", "args": [[1]]}]},
                               "services[0] (a).args[0]")
        self.assertLaunchError({**self.ok, "domain_id": 300}, "domain_id", "outside")
        self.assertLaunchError({**self.ok, "grace_s": "soon"}, "grace_s", "number")
        self.assertLaunchError({"services": [{"name": "a", "executable": "x",
                                              "mission_end": "yes"}]},
                               "mission_end", "true or false")
        self.assertLaunchError({"services": {"a": 1}}, "services", "list")

    def test_bad_names_and_duplicates(self):
        self.assertLaunchError({"services": [{"name": "A b", "executable": "x"}]},
                               "services[0].name")
        self.assertLaunchError({"services": [{"name": "a", "executable": "x"},
                                             {"name": "a", "executable": "y"}]},
                               "services[1] (a).name", "twice")

    def test_readiness_endpoints(self):
        self.assertLaunchError({"services": [{"name": "a", "executable": "x",
                                              "ready": {"matched": ["rt/trustfly/x"]}}]},
                               "ready.matched", "pub TOPIC")
        launch = self.load({"services": [{"name": "a", "executable": "x", "ready": {
            "matched": {"pub rt/trustfly/vehicle_state": 3}}}]})
        self.assertEqual(launch.services[0].ready.matched, {"pub rt/trustfly/vehicle_state": 3})
        self.assertLaunchError({"services": [{"name": "a", "executable": "x", "status_file": False,
                                              "ready": {"matched": ["pub x"]}}]},
                               "ready.matched", "status file")

    def test_hosts_and_network(self):
        self.assertLaunchError({"services": [{"name": "a", "executable": "x", "host": "v"}]},
                               "services[0] (a).host", "only with hosts")
        self.assertLaunchError({**self.ok, "network": {"discovery": "peers"}}, "network",
                               "only with hosts")
        hosts = {"hosts": {"vehicle": {}, "ground": None}}
        self.assertLaunchError({**hosts, **self.ok}, "network", "missing")
        self.assertLaunchError({**hosts, "network": {"discovery": "smoke"}, **self.ok},
                               "network.discovery", "smoke")
        self.assertLaunchError({**hosts, "network": {"discovery": "peers"}, **self.ok},
                               "services[0] (a).host", "missing")
        self.assertLaunchError({**hosts, "network": {"discovery": "peers"},
                                "services": [{"name": "a", "executable": "x", "host": "moon"}]},
                               "services[0] (a).host", "moon")
        self.assertLaunchError({**hosts, "network": {"discovery": "server"},
                                "services": [{"name": "a", "executable": "x", "host": "ground"}]},
                               "network.server", "missing")
        self.assertLaunchError({"hosts": {"vehicle": {"address": "10.1.0.5"}},
                                "network": {"discovery": "peers"},
                                "services": [{"name": "a", "executable": "x", "host": "vehicle"}]},
                               "hosts.vehicle.address", "10.77.0.0/24")

    def test_discovery_server_is_service_zero(self):
        launch = self.load({"hosts": {"vehicle": {}, "ground": {}},
                            "network": {"discovery": "server", "server": {"host": "ground",
                                                                          "port": 11999}},
                            "services": [{"name": "a", "executable": "x", "host": "vehicle"}]})
        self.assertEqual([s.name for s in launch.services], ["discovery", "a"])
        self.assertEqual([s.index for s in launch.services], [0, 1])
        d = launch.services[0]
        self.assertEqual(d.host, "ground")
        self.assertIn("10.77.0.11", d.args)
        self.assertIn("11999", d.args)

    def test_substitution(self):
        launch = self.load({"params": {"flag": ["--lockstep"], "n": 3, "empty": [],
                                       "out": "${run_dir}/r"},
                            "domain_id": "${n}",
                            "services": [{"name": "a", "executable": "${build}/x",
                                          "args": ["${flag}", "${empty}", "n=${n}", "$${n}",
                                                   "${out}"],
                                          "env": {"K": "${root}"}}]})
        s = launch.services[0]
        self.assertEqual(launch.domain_id, 3)
        self.assertEqual(s.executable, "/b/x")
        self.assertEqual(s.args, ["--lockstep", "n=3", "${n}", f"{self.dir}/r"])
        self.assertEqual(s.env, {"K": ROOT})
        self.assertLaunchError({"services": [{"name": "a", "executable": "${nope}"}]},
                               "t.yaml: services[0].executable", "${nope}",
                               "unknown variable")

    def test_set_overrides_params_and_rejects_unknown(self):
        path = self.write({"params": {"forest": "dense", "flag": ["--lockstep"]},
                           "services": [{"name": "a", "executable": "x",
                                         "args": ["${forest}", "${flag}"]}]})
        overrides = dict(lf.parse_set(t) for t in ("forest=sparse", "flag=[]"))
        launch = lf.load(path, overrides, {"run_dir": self.dir, "root": ROOT, "build": "/b"})
        self.assertEqual(launch.services[0].args, ["sparse"])
        with self.assertRaises(lf.LaunchError) as cm:
            lf.load(path, {"forrest": "x"}, {"run_dir": self.dir, "root": ROOT, "build": "/b"})
        self.assertIn("params.forrest", str(cm.exception))

    def test_project_launch_files_load(self):
        for name in sorted(os.listdir(os.path.join(ROOT, "orchestration", "launch"))):
            if name.endswith(".yaml"):
                with self.subTest(name=name):
                    launch = lf.load(os.path.join(ROOT, "orchestration", "launch", name), None,
                                     {"run_dir": self.dir, "root": ROOT, "build": "/b"})
                    self.assertEqual(sum(s.mission_end for s in launch.services), 1)
                    names = [s.name for s in launch.services if s.name != "discovery"]
                    self.assertEqual(names, ["perception", "trust", "planner", "operator", "sim"])


class Policies(unittest.TestCase):
    def test_backoff_doubles_up_to_the_cap(self):
        p = lf.RestartPolicy(budget=5, backoff_s=0.5, backoff_max_s=3.0)
        self.assertEqual([p.delay_s(k) for k in range(1, 6)], [0.5, 1.0, 2.0, 3.0, 3.0])


class Profiles(Tmp):
    """The generated profiles file: valid XML, the project's profiles kept, per host a
    participant profile with the right transports and discovery."""

    def generate(self, discovery):
        launch = self.load({"hosts": {"vehicle": {}, "ground": {"address": "10.77.0.30"}},
                            "network": {"discovery": discovery, "server": {"host": "ground"}}
                            if discovery == "server" else {"discovery": discovery},
                            "services": [{"name": "a", "executable": "x", "host": "vehicle"}]})
        out = os.path.join(self.dir, "qos", "profiles.xml")
        netemu.write_profiles(os.path.join(ROOT, "orchestration", "qos", "profiles.xml"), out,
                              launch.network)
        ns = {"d": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
        root = ET.parse(out).getroot()
        parts = {p.get("profile_name"): p for p in root.iter(f"{{{ns['d']}}}participant")}
        return root, parts, ns

    def test_peers(self):
        root, parts, ns = self.generate("peers")
        self.assertIn("trustfly_localhost", parts)
        v = parts["trustfly_host_vehicle"]
        peers = [a.text for a in v.findall(".//d:initialPeersList//d:address", ns)]
        self.assertEqual(peers, ["10.77.0.10", "10.77.0.30"])
        self.assertEqual(v.find(".//d:useBuiltinTransports", ns).text, "false")
        tids = [t.text for t in v.findall(".//d:userTransports/d:transport_id", ns)]
        self.assertEqual(tids, ["trustfly_shm", "trustfly_udp_host_vehicle"])
        desc = [d for d in root.iter(f"{{{ns['d']}}}transport_descriptor")
                if d.find("d:transport_id", ns).text == "trustfly_udp_host_vehicle"][0]
        self.assertEqual(desc.find(".//d:interfaceWhiteList/d:address", ns).text, "10.77.0.10")

    def test_server(self):
        _, parts, ns = self.generate("server")
        g = parts["trustfly_host_ground"]
        self.assertEqual(g.find(".//d:discoveryProtocol", ns).text, "CLIENT")
        self.assertEqual(g.find(".//d:RemoteServer", ns).get("prefix"),
                         "44.53.00.5f.45.50.52.4f.53.49.4d.41")
        loc = g.find(".//d:RemoteServer//d:udpv4", ns)
        self.assertEqual((loc.find("d:address", ns).text, loc.find("d:port", ns).text),
                         ("10.77.0.30", "11811"))


class Runs(Tmp):
    """Whole supervisor runs over fake services (each a few seconds at most)."""

    def up(self, doc, *extra, timeout=30):
        path = self.write(doc)
        self.run_dir = os.path.join(self.dir, "run")
        r = subprocess.run([PY, TRUSTFLY, "up", path, "--run-dir", self.run_dir] + list(extra),
                           capture_output=True, text=True, timeout=timeout)
        self.out = r.stdout + r.stderr
        return r.returncode

    def sup(self):
        with open(os.path.join(self.run_dir, "supervisor.json")) as f:
            return json.load(f)

    def test_ordered_start_and_mission_end(self):
        rc = self.up({"status_period_s": 0.05, "services": [
            fake("first", "ready"),
            fake("second", "ready", ready={"matched": ["sub rt/x"]}),
            fake("last", "end", mission_end=True)]})
        self.assertEqual(rc, 0, self.out)
        order = [l.split()[1] for l in self.out.splitlines() if l.endswith("s)") and " ready " in l]
        self.assertEqual(order, ["first", "second", "last"], self.out)
        doc = self.sup()
        self.assertEqual(doc["state"], "completed")
        self.assertEqual({n: s["state"] for n, s in doc["services"].items()},
                         {"first": "stopped", "second": "stopped", "last": "stopped"})
        self.assertEqual(doc["services"]["first"]["exit_codes"], [0])  # stopped by SIGINT
        self.assertFalse(os.path.exists(os.path.join(self.run_dir, "supervisor.pid")))
        with open(os.path.join(self.run_dir, "logs", "first.log")) as f:
            log = f.read()
        self.assertIn("==== supervisor: first start 1", log)
        self.assertIn("fake: stopped", log)

    def test_crash_loop_spends_the_budget(self):
        rc = self.up({"status_period_s": 0.05, "services": [
            fake("ok", "ready"),
            fake("bad", "crash", restart={"budget": 2, "backoff_s": 0.05},
                 fake_args={"after-s": 0.1})]})
        self.assertEqual(rc, runner.EXIT_SERVICE_FAILED + 1, self.out)
        bad = self.sup()["services"]["bad"]
        self.assertEqual((bad["state"], bad["restarts"], bad["exit_codes"]),
                         ("failed", 2, [1, 1, 1]))
        self.assertIn("restart budget (2) spent", self.out)

    def test_non_critical_service_fails_alone(self):
        # A crash loop, a config error and a never-ready service, none mission-critical: each
        # is restarted while its budget lasts, then left failed; the mission still ends with 0.
        rc = self.up({"status_period_s": 0.05, "services": [
            fake("loop", "crash", critical=False, restart={"budget": 2, "backoff_s": 0.05},
                 fake_args={"after-s": 0.1}),
            fake("cfg", "config", critical=False),
            fake("deafmatch", "unmatched", critical=False,
                 ready={"matched": ["sub rt/x"], "timeout_s": 0.5}),
            fake("last", "end", mission_end=True, fake_args={"after-s": 2.0})]})
        self.assertEqual(rc, 0, self.out)
        doc = self.sup()
        self.assertEqual(doc["state"], "completed")
        loop = doc["services"]["loop"]
        self.assertEqual((loop["state"], loop["restarts"], loop["exit_codes"]),
                         ("failed", 2, [1, 1, 1]), self.out)
        self.assertEqual((doc["services"]["cfg"]["state"], doc["services"]["cfg"]["exit_codes"]),
                         ("failed", [2]))
        self.assertEqual(doc["services"]["deafmatch"]["state"], "failed")
        self.assertEqual(doc["services"]["last"]["exit_codes"], [0])
        self.assertEqual(self.out.count("not mission-critical: the mission goes on without it"),
                         3, self.out)

    def test_disabled_service_is_left_out_and_positions_kept(self):
        doc = {"params": {"extra": False}, "services": [
            fake("a", "ready"), fake("off", "crash", enabled="${extra}"),
            fake("bad", "config")]}
        launch = lf.load(self.write(doc), {}, {"run_dir": self.dir, "root": ROOT,
                                              "build": self.dir})
        self.assertEqual([(s.name, s.index) for s in launch.services], [("a", 0), ("bad", 2)])
        rc = self.up(doc)
        self.assertEqual(rc, runner.EXIT_SERVICE_FAILED + 2, self.out)   # "bad" keeps index 2
        self.assertNotIn("off", self.sup()["services"])
        launch = lf.load(self.write(doc), {"extra": True}, {"run_dir": self.dir, "root": ROOT,
                                                          "build": self.dir})
        self.assertEqual([s.name for s in launch.services], ["a", "off", "bad"])
        self.assertLaunchError({"services": [fake("a", "end", mission_end=True, critical=False)]},
                               "critical", "always critical")
        self.assertLaunchError({"services": [fake("a", "ready", enabled="sometimes")]},
                               "enabled", "true or false")

    def test_config_error_is_not_restarted(self):
        rc = self.up({"services": [fake("ok", "ready"), fake("bad", "config"),
                                   fake("never", "ready")]})
        self.assertEqual(rc, runner.EXIT_SERVICE_FAILED + 1, self.out)
        doc = self.sup()
        self.assertEqual(doc["services"]["bad"]["restarts"], 0)
        self.assertEqual(doc["services"]["bad"]["exit_codes"], [2])
        self.assertEqual(doc["services"]["never"]["exit_codes"], [])   # never started
        self.assertIn("bad config key", self.out)                    # its log's tail is shown

    def test_killed_service_is_restarted(self):
        path = self.write({"status_period_s": 0.05, "restart": {"backoff_s": 0.05}, "services": [
            fake("victim", "ready"), fake("end", "end", mission_end=True,
                                          fake_args={"after-s": 3.0})]})
        run_dir = self.run_dir = os.path.join(self.dir, "run")
        p = subprocess.Popen([PY, TRUSTFLY, "up", path, "--run-dir", run_dir],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        pid = wait_for(lambda: (self.sup()["services"]["victim"]["pid"]
                                if self.sup()["state"] == "running" else None))
        os.kill(pid, signal.SIGKILL)
        out, _ = p.communicate(timeout=30)
        self.assertEqual(p.returncode, 0, out)
        victim = self.sup()["services"]["victim"]
        self.assertEqual(victim["restarts"], 1, out)
        self.assertEqual(victim["exit_codes"][0], -signal.SIGKILL)
        self.assertIn("killed by SIGKILL; restart 1 of 3", out)

    def test_not_ready_in_time(self):
        rc = self.up({"services": [fake("a", "unmatched",
                                        ready={"matched": ["sub rt/x"], "timeout_s": 0.8})]})
        self.assertEqual(rc, runner.EXIT_SERVICE_NOT_READY + 0, self.out)
        self.assertIn("sub rt/x (0 of 1 matched)", self.sup()["reason"])

    def test_missing_executable_is_a_launch_error(self):
        rc = self.up({"services": [{"name": "a", "executable": "/nonexistent/trustfly-x"}]})
        self.assertEqual(rc, runner.EXIT_USAGE, self.out)
        self.assertIn("services[0] (a).executable", self.out)

    def test_bad_launch_file_exit_2(self):
        rc = self.up({"services": [{"name": "a", "executable": "x", "colour": "red"}]})
        self.assertEqual(rc, runner.EXIT_USAGE)
        self.assertIn("services[0].colour: unknown key", self.out)

    def test_timeout(self):
        rc = self.up({"timeout_s": 1.0, "services": [fake("a", "ready")]})
        self.assertEqual(rc, runner.EXIT_TIMEOUT, self.out)

    def test_grace_then_sigkill(self):
        rc = self.up({"timeout_s": 1.0, "grace_s": 0.3, "services": [fake("a", "deaf")]})
        self.assertEqual(rc, runner.EXIT_TIMEOUT, self.out)
        self.assertIn("did not stop within 0.3 s of SIGINT; SIGKILL", self.out)
        self.assertEqual(self.sup()["services"]["a"]["exit_codes"], [-signal.SIGKILL])

    def test_detach_status_down_and_busy(self):
        rc = self.up({"status_period_s": 0.05, "services": [
            fake("a", "ready"), fake("b", "ready")]}, "--detach")
        self.assertEqual(rc, 0, self.out)
        with open(os.path.join(self.run_dir, "supervisor.pid")) as f:
            pid = int(f.read())
        try:
            st = subprocess.run([PY, TRUSTFLY, "status", "--run-dir", self.run_dir],
                                capture_output=True, text=True, timeout=10)
            self.assertEqual(st.returncode, 0, st.stdout)
            rows = {l.split()[0]: l.split() for l in st.stdout.splitlines()[2:]}
            self.assertEqual(rows["a"][1:3], ["local", "ready"])
            self.assertIn("cycles=", st.stdout)
            self.assertIn("inputs_rejected=2", st.stdout)       # non-zero issue counters
            self.assertNotIn("dropped=0", st.stdout)            # zero ones are not
            js = json.loads(subprocess.run([PY, TRUSTFLY, "status", "--run-dir", self.run_dir,
                                            "--json"], capture_output=True, text=True).stdout)
            self.assertEqual(js["services"]["b"]["status"]["state"], "ready")
            # a second supervisor in the same run dir is refused
            self.assertEqual(self.up({"services": [fake("a", "ready")]}), runner.EXIT_BUSY)
        finally:
            down = subprocess.run([PY, TRUSTFLY, "down", "--run-dir", self.run_dir],
                                  capture_output=True, text=True, timeout=30)
        self.assertEqual(down.returncode, 0, down.stdout)
        self.assertFalse(runner.pid_alive(pid))
        doc = self.sup()
        self.assertEqual((doc["state"], doc["exit_code"]), ("stopped", 128 + signal.SIGTERM))
        st = subprocess.run([PY, TRUSTFLY, "status", "--run-dir", self.run_dir],
                            capture_output=True, text=True, timeout=10)
        self.assertEqual(st.returncode, 1)


def wait_for(fn, timeout_s=15.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            v = fn()
        except (OSError, ValueError, KeyError):
            v = None
        if v:
            return v
        time.sleep(0.05)
    raise AssertionError("timed out")


if __name__ == "__main__":
    unittest.main(verbosity=2)
