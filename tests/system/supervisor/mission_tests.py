#!/usr/bin/env python3
"""System tests of the supervisor with the five real services (sparse forest, lockstep):

  up          `up mission.yaml --detach`, `status` shows all five ready, the mission reaches the
              goal, the run dir is complete and the supervisor ends "completed"
  restart     trust is killed with SIGKILL mid-flight: restarted once (restarts=1, exit code -9
              recorded) and the mission still reaches the goal
  bad_config  trust gets a config file that does not exist: it exits 2, is not restarted, and
              `up` ends at once with exit code 10 + 1 (trust is service 1); later services never
              start
  two_hosts M the two-host launch file with discovery M (multicast, peers, discovery_server) in
              network namespaces: the goal is reached with operator inputs from the ground host,
              and the namespaces, bridge and shm folders are gone afterwards

  mission_tests.py SCENARIO [MODE] --domain N [--build DIR]
Exit 0 pass, 1 fail, 77 skipped (emulated hosts need root and `ip netns`).
"""
import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(HERE)))
sys.path.insert(0, os.path.join(ROOT, "orchestration"))
sys.path.insert(0, os.path.join(ROOT, "tests", "tools"))
import yaml  # noqa: E402

from supervisor import netemu  # noqa: E402
from script_checks import Failed, check, read_json, wait_for  # noqa: E402

TRUSTFLY = os.path.join(ROOT, "orchestration", "trustfly")
LAUNCH = os.path.join(ROOT, "orchestration", "launch")
PY = sys.executable
SPARSE = ["--set", "forest=sparse"]


class Run:
    def __init__(self, args, work):
        self.args = args
        self.run_dir = os.path.join(work, "run")
        self.env = dict(os.environ, TRUSTFLY_BUILD_DIR=args.build, ROS_DOMAIN_ID=str(args.domain))
        self.proc = None

    def cmd(self, *a):
        return [PY, TRUSTFLY] + list(a)

    def up(self, launch, *extra, timeout=240):
        """Foreground `up`; returns (exit code, output)."""
        r = subprocess.run(self.cmd("up", launch, "--run-dir", self.run_dir, "--domain",
                                    str(self.args.domain), *extra),
                           env=self.env, capture_output=True, text=True, timeout=timeout)
        return r.returncode, r.stdout + r.stderr

    def start(self, launch, *extra):
        self.proc = subprocess.Popen(self.cmd("up", launch, "--run-dir", self.run_dir, "--domain",
                                              str(self.args.domain), *extra),
                                     env=self.env, stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True)

    def sup(self):
        return read_json(os.path.join(self.run_dir, "supervisor.json"))

    def status(self, *extra):
        r = subprocess.run(self.cmd("status", "--run-dir", self.run_dir, *extra), env=self.env,
                           capture_output=True, text=True, timeout=30)
        return r.returncode, r.stdout

    def metrics(self):
        return read_json(os.path.join(self.run_dir, "report", "metrics.json"))

    def cleanup(self):
        if self.proc is not None and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.proc.kill()
        if os.path.exists(os.path.join(self.run_dir, "supervisor.pid")):
            subprocess.run(self.cmd("down", "--run-dir", self.run_dir), env=self.env,
                           capture_output=True, timeout=60)


def check_goal(run, out):
    m = run.metrics()
    check(m is not None, f"no metrics.json; output:\n{out[-3000:]}")
    check(m["reached_goal"] is True and m["collisions"] == 0 and m["num_inputs"] > 0,
          f"mission: reached_goal={m['reached_goal']} collisions={m['collisions']} "
          f"inputs={m['num_inputs']}")
    return m


def scenario_up(run):
    mission = os.path.join(LAUNCH, "mission.yaml")
    rc, out = run.up(mission, "--detach", *SPARSE, timeout=120)
    check(rc == 0, f"up --detach exited {rc}:\n{out}")
    src, table = run.status()
    _, js = run.status("--json")
    doc = json.loads(js)
    states = {n: s["state"] for n, s in doc["services"].items()}
    # The mission may already be over on a fast machine; then everything has stopped cleanly.
    if doc["state"] == "running":
        check(src == 0, f"status exited {src} while running:\n{table}")
        check(states == {n: "ready" for n in ("perception", "trust", "planner", "operator", "sim")},
              f"not all five ready: {states}")
        for name in states:
            check(any(l.split()[:3] == [name, "local", "ready"] for l in table.splitlines()),
                  f"status table lacks a ready row for {name}:\n{table}")
    print(table)
    wait_for(lambda: (run.sup() or {}).get("state") in ("completed", "failed", "stopped"), 300,
             "the mission's end")
    doc = run.sup()
    check(doc["state"] == "completed" and doc["exit_code"] == 0,
          f"supervisor ended {doc['state']} ({doc['exit_code']}: {doc['reason']})")
    m = check_goal(run, "")
    for f in ("logs/sim.log", "logs/planner.log", "status/sim.json", "report/timeline.csv",
              "report/map.bt", "supervisor.log"):
        check(os.path.getsize(os.path.join(run.run_dir, f)) > 0, f"{f} missing or empty")
    check(not os.path.exists(os.path.join(run.run_dir, "supervisor.pid")), "supervisor.pid left")
    return f"goal in {m['duration_s']:.1f} s sim time, status showed {sorted(set(states.values()))}"


def scenario_restart(run):
    run.start(os.path.join(LAUNCH, "mission.yaml"), *SPARSE)
    wait_for(lambda: (run.sup() or {}).get("state") == "running", 120, "all services ready")
    # mid-flight: 100 planning cycles flown
    wait_for(lambda: ((read_json(os.path.join(run.run_dir, "status", "sim.json")) or {})
                      .get("counters", {}).get("cycle_ticks", 0) >= 100), 120, "100 cycles")
    pid = run.sup()["services"]["trust"]["pid"]
    os.kill(pid, signal.SIGKILL)
    wait_for(lambda: ((run.sup() or {})["services"]["trust"]["restarts"] == 1 and
                      run.sup()["services"]["trust"]["state"] == "ready"), 60,
             "trust restarted and ready")
    out, _ = run.proc.communicate(timeout=300)
    check(run.proc.returncode == 0, f"up exited {run.proc.returncode}:\n{out[-3000:]}")
    trust = run.sup()["services"]["trust"]
    check(trust["restarts"] == 1, f"trust restarts = {trust['restarts']}")
    check(trust["exit_codes"][0] == -signal.SIGKILL, f"trust exit codes {trust['exit_codes']}")
    check("trust killed by SIGKILL; restart 1 of 3" in out, f"no restart message:\n{out}")
    m = check_goal(run, out)
    return f"trust restarted once (pid {pid} killed), goal in {m['duration_s']:.1f} s sim time"


def scenario_bad_config(run):
    with open(os.path.join(LAUNCH, "mission.yaml")) as f:
        doc = yaml.safe_load(f)
    doc["name"] = "bad_config"
    trust = next(s for s in doc["services"] if s["name"] == "trust")
    trust["config"] = os.path.join(run.run_dir, "no-such-trust.yaml")
    path = os.path.join(os.path.dirname(run.run_dir), "bad_config.yaml")
    with open(path, "w") as f:
        yaml.safe_dump(doc, f)
    t0 = time.monotonic()
    rc, out = run.up(path, *SPARSE, timeout=120)
    wall = time.monotonic() - t0
    check(rc == 11, f"up exited {rc}, expected 11 (service 1 = trust failed for good):\n{out}")
    s = run.sup()["services"]
    check(s["trust"]["exit_codes"] == [2] and s["trust"]["restarts"] == 0,
          f"trust: exit codes {s['trust']['exit_codes']}, restarts {s['trust']['restarts']}")
    check(all(s[n]["exit_codes"] == [] for n in ("planner", "operator", "sim")),
          "a service after trust was started")
    check(s["perception"]["state"] == "stopped", f"perception {s['perception']['state']}")
    check("no-such-trust.yaml" in out, f"the trust log's tail is not shown:\n{out}")
    return f"exit 11 after {wall:.1f} s, trust not restarted"


def scenario_two_hosts(run, mode):
    reason = netemu.netns_available()
    if reason:
        print(f"SKIP two_hosts {mode}: {reason}")
        sys.exit(77)
    rc, out = run.up(os.path.join(LAUNCH, f"two_hosts_{mode}.yaml"), *SPARSE, timeout=280)
    check(rc == 0, f"up exited {rc}:\n{out[-4000:]}")
    m = check_goal(run, out)
    doc = run.sup()
    net = doc["network"]
    check(net["kind"] == "emulated" and doc["services"]["operator"]["host"] == "ground",
          f"not two emulated hosts: {net}")
    left = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout
    for h in net["hosts"].values():
        check(h["netns"] not in left, f"netns {h['netns']} left behind")
        check(not os.path.exists(h["shm"]), f"{h['shm']} left behind")
    check(subprocess.run(["ip", "link", "show", net["bridge"]], capture_output=True).returncode
          != 0, f"bridge {net['bridge']} left behind")
    return (f"{mode}: goal in {m['duration_s']:.1f} s sim time, {m['num_inputs']} inputs from "
            "the ground host")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("scenario", choices=["up", "restart", "bad_config", "two_hosts"])
    p.add_argument("mode", nargs="?", choices=["multicast", "peers", "discovery_server"])
    p.add_argument("--domain", type=int, required=True)
    p.add_argument("--build", default=os.path.join(ROOT, "build"),
                   help="build tree with the services (TRUSTFLY_BUILD_DIR wins if set)")
    args = p.parse_args()
    args.build = os.environ.get("TRUSTFLY_BUILD_DIR") or args.build
    if args.scenario == "two_hosts" and not args.mode:
        p.error("two_hosts needs a discovery mode")
    t0 = time.monotonic()
    with tempfile.TemporaryDirectory(prefix=f"tf-sup-{args.scenario}-") as work:
        run = Run(args, work)
        try:
            if args.scenario == "two_hosts":
                msg = scenario_two_hosts(run, args.mode)
            else:
                msg = globals()[f"scenario_{args.scenario}"](run)
        except Failed as e:
            print(f"FAIL {args.scenario} {args.mode or ''}: {e}")
            for name in ("sim", "trust", "planner", "operator"):
                log = os.path.join(run.run_dir, "logs", f"{name}.log")
                if os.path.exists(log):
                    with open(log, errors="replace") as f:
                        print(f"--- {name}.log (tail)\n" + "".join(f.readlines()[-8:]))
            return 1
        finally:
            run.cleanup()
    print(f"PASS {args.scenario} {args.mode or ''}: {msg} ({time.monotonic() - t0:.0f} s wall)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
