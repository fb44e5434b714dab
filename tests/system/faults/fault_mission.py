#!/usr/bin/env python3
"""fault_mission.py SCENARIO --build DIR --domain ID [--nfq-delay EXE] [--keep DIR]

One sparse-forest mission (seed 1, trust-aware, synthetic pilot 1) through the five real services
with one fault injected (SPEC 6; docs/reliability.md "Faults"). The mission must reach the goal
with zero collisions, the stated outcome is asserted from the recorded data (metrics.json,
timeline.csv, the services' status files and logs), and each scenario first proves that its fault
really happened, so a test cannot pass by accident.

  kill     kill -9 of each service in turn mid-mission (perception, trust, operator, planner,
           sim): each is restarted once, the sim resumes its flight from its checkpoint and the
           timeline covers the whole flight without a gap or a repeat.
  cut      two hosts (network namespaces on a bridge, each with its own /dev/shm): "vehicle"
           (sim, operator) and "compute" (perception, trust, planner). The compute host's bridge
           port goes down for 3 s: the vehicle brakes and hovers, then flies on.
  lossy    the same two hosts; 20 % packet loss and 50 ms added delay in each direction between
           them (iptables statistic + NFQUEUE/nfq_delay) for the whole flight: it completes.
  esdf     perception frozen (SIGSTOP) for 6 s: the planner refuses to plan (STALE_ESDF), the
           vehicle hovers, and flies on when the ESDF returns.
  resume   lockstep: the sim is killed mid-flight (while every other service holds the tick it had
           not committed) and restarted with its checkpoint; each service re-publishes its output
           of the resent tick, and the resumed flight equals the uninterrupted batch flight of
           the same seed (trustfly-mission) in every metric and timeline value but wall times.

All but `resume` run realtime at speed 1 (why: docs/reliability.md). The services are started and
restarted by this script's own restart loop (back-off 0.5 s doubling to 4 s, 3 restarts per
service); orchestration/trustfly's supervisor is not used. Exit 0 pass, 1 fail, 77 skipped (not
root, a tool missing). Python 3 standard library only.
"""
import argparse
import csv
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
QOS = os.path.join(ROOT, "orchestration", "qos", "profiles.xml")
FOREST, SEED, METHOD, PILOT = "sparse", 1, "trust-aware", 1
ORDER = ["perception", "trust", "planner", "operator"]  # the sim starts last
SKIP = 77


def log(msg):
    print(f"[faults {time.strftime('%H:%M:%S')}] {msg}", flush=True)


class Failure(Exception):
    pass


def check(cond, msg):
    if not cond:
        raise Failure(msg)
    log("ok: " + msg)


# ---------------------------------------------------------------------------------------------
# Hosts: the machine itself, or a network namespace with its own /dev/shm (a mount namespace
# held open by a sleeping process, so every service of that host shares one tmpfs).

class Host:
    def __init__(self, name, netns=None):
        self.name, self.netns, self.holder = name, netns, None

    def start(self):
        if self.netns is None:
            return
        self.holder = subprocess.Popen(
            ["ip", "netns", "exec", self.netns, "unshare", "--mount", "--propagation", "private",
             "sh", "-c", "mount -t tmpfs -o size=1g tmpfs /dev/shm && echo up && exec sleep 100000"],
            stdout=subprocess.PIPE, text=True, start_new_session=True)
        if self.holder.stdout.readline().strip() != "up":
            raise Failure(f"host {self.name}: cannot make its /dev/shm")

    def prefix(self):
        if self.holder is None:
            return []
        return ["nsenter", "-t", str(self.holder.pid), "-m", "-n", "--"]

    def stop(self):
        if self.holder is not None:
            self.holder.kill()
            self.holder.wait()


class Network:
    """Two hosts on a bridge in a third namespace: the fault tools act on the bridge ports."""

    def __init__(self, tag):
        self.tag = tag
        self.bridge_ns = f"{tag}br"
        self.hosts = {}  # name -> (netns, address, bridge-side port, host-side interface)

    def sh(self, *cmd):
        r = subprocess.run(list(cmd), capture_output=True, text=True)
        if r.returncode != 0:
            raise Failure(f"{' '.join(cmd)}: {r.stderr.strip()}")
        return r.stdout

    def up(self, names):
        self.sh("ip", "netns", "add", self.bridge_ns)
        self.sh("ip", "-n", self.bridge_ns, "link", "add", "br0", "type", "bridge")
        self.sh("ip", "-n", self.bridge_ns, "link", "set", "br0", "up")
        for i, name in enumerate(names):
            ns, port, ifc = f"{self.tag}{name[0]}", f"{self.tag}{name[0]}p", f"{self.tag}{name[0]}i"
            # Test-only addresses (RFC 2544 benchmarking range) inside our own namespaces.
            addr = f"198.19.{self.tag_octet()}.{i + 1}"
            self.sh("ip", "netns", "add", ns)
            self.sh("ip", "link", "add", ifc, "type", "veth", "peer", "name", port)
            self.sh("ip", "link", "set", ifc, "netns", ns)
            self.sh("ip", "link", "set", port, "netns", self.bridge_ns)
            self.sh("ip", "-n", self.bridge_ns, "link", "set", port, "master", "br0")
            self.sh("ip", "-n", self.bridge_ns, "link", "set", port, "up")
            self.sh("ip", "-n", ns, "addr", "add", addr + "/24", "dev", ifc)
            self.sh("ip", "-n", ns, "link", "set", "lo", "up")
            self.sh("ip", "-n", ns, "link", "set", ifc, "up")
            self.sh("ip", "-n", ns, "link", "set", ifc, "multicast", "on")
            self.sh("ip", "-n", ns, "route", "add", "224.0.0.0/4", "dev", ifc)
            self.hosts[name] = (ns, addr, port, ifc)

    def tag_octet(self):
        return int(re.sub(r"\D", "", self.tag) or "0") % 250

    def set_port(self, name, up):
        self.sh("ip", "-n", self.bridge_ns, "link", "set", self.hosts[name][2], "up" if up else "down")

    def iptables(self, name, *args):
        return self.sh("ip", "netns", "exec", self.hosts[name][0], "iptables", *args)

    def down(self):
        for ns in [h[0] for h in self.hosts.values()] + [self.bridge_ns]:
            pids = subprocess.run(["ip", "netns", "pids", ns], capture_output=True, text=True).stdout
            for pid in pids.split():
                try:
                    os.kill(int(pid), signal.SIGKILL)
                except (ProcessLookupError, ValueError):
                    pass
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)


# ---------------------------------------------------------------------------------------------
# Services and the restart loop.

class Service:
    def __init__(self, name, exe, args, host, run_dir, env):
        self.name, self.exe, self.args, self.host, self.env = name, exe, args, host, env
        self.log_path = os.path.join(run_dir, "logs", f"{name}.log")
        self.status_path = os.path.join(run_dir, "status", f"{name}.json")
        self.proc = None
        self.restarts = 0
        self.exit_codes = []
        self.incarnations = 0

    def start(self):
        argv = self.host.prefix() + [self.exe] + self.args + ["--status-file", self.status_path,
                                                              "--status-period-s", "0.2"]
        with open(self.log_path, "a") as logf:
            logf.write(f"==== incarnation {self.incarnations + 1}: {' '.join(argv)}\n")
            logf.flush()
            # cwd: the run directory takes whatever a service writes by default (perception's map).
            self.proc = subprocess.Popen(argv, env=self.env, stdin=subprocess.DEVNULL, stdout=logf,
                                         stderr=subprocess.STDOUT, start_new_session=True,
                                         cwd=os.path.dirname(os.path.dirname(self.log_path)))
        self.incarnations += 1

    def status(self):
        try:
            with open(self.status_path) as f:
                return json.load(f)
        except (OSError, ValueError):
            return {}

    def ready(self):
        s = self.status()
        return (self.proc is not None and self.proc.poll() is None and s.get("pid") == self.proc.pid
                and s.get("state") == "ready")

    def log_text(self):
        try:
            with open(self.log_path, errors="replace") as f:
                return f.read()
        except OSError:
            return ""


class Fleet:
    """Starts the services and restarts any that dies (except the sim's clean end of mission)."""
    BUDGET = 3

    def __init__(self, services):
        self.services = services  # name -> Service
        self.lock = threading.Lock()
        self.stopping = False
        self.mission_over = threading.Event()
        self.sim_rc = None
        self.thread = threading.Thread(target=self.watch, daemon=True)

    def start(self, timeout_s=90.0):
        for name in ORDER:
            self.services[name].start()
        self.wait_ready(ORDER, timeout_s)
        self.services["sim"].start()
        self.wait_ready(["sim"], timeout_s)
        self.thread.start()

    def wait_ready(self, names, timeout_s):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if all(self.services[n].ready() for n in names):
                return
            for n in names:
                p = self.services[n].proc
                if p is not None and p.poll() is not None and not self.thread.is_alive():
                    raise Failure(f"trustfly-{n} exited with {p.returncode} while starting:\n"
                                  + self.services[n].log_text()[-3000:])
            time.sleep(0.1)
        raise Failure("not ready in time: " + ", ".join(n for n in names if not self.services[n].ready()))

    def watch(self):
        backoff = {n: 0.5 for n in self.services}
        while not self.stopping:
            for name, s in self.services.items():
                with self.lock:
                    if self.stopping or s.proc is None:
                        continue
                    rc = s.proc.poll()
                    if rc is None:
                        continue
                    if name == "sim" and rc == 0:
                        self.sim_rc = 0
                        self.mission_over.set()
                        continue
                    if s.exit_codes and s.exit_codes[-1][0] == s.incarnations:
                        continue  # already handled, waiting out the back-off
                    s.exit_codes.append((s.incarnations, rc))
                    log(f"trustfly-{name} exited with {rc}")
                    if s.restarts >= self.BUDGET or rc == 2:
                        log(f"trustfly-{name}: restart budget spent (or bad config); mission fails")
                        if name == "sim":
                            self.sim_rc = rc
                            self.mission_over.set()
                        continue
                    delay = backoff[name]
                    backoff[name] = min(4.0, delay * 2)
                threading.Timer(delay, self.restart, args=(name,)).start()
            time.sleep(0.1)

    def restart(self, name):
        with self.lock:
            if self.stopping:
                return
            s = self.services[name]
            s.restarts += 1
            log(f"restarting trustfly-{name} (restart {s.restarts})")
            s.start()

    def kill9(self, name):
        with self.lock:
            p = self.services[name].proc
            log(f"kill -9 trustfly-{name} (pid {p.pid})")
            os.kill(p.pid, signal.SIGKILL)

    def wait_restarted(self, name, count, timeout_s=60.0):
        deadline = time.monotonic() + timeout_s
        s = self.services[name]
        while time.monotonic() < deadline:
            if s.restarts >= count and s.ready():
                log(f"trustfly-{name} is back (pid {s.proc.pid})")
                return
            time.sleep(0.1)
        raise Failure(f"trustfly-{name} did not come back within {timeout_s:.0f} s:\n"
                      + s.log_text()[-3000:])

    def stop(self):
        with self.lock:
            self.stopping = True
        procs = [s.proc for s in self.services.values() if s.proc is not None]
        for p in procs:
            if p.poll() is None:
                try:
                    os.kill(p.pid, signal.SIGCONT)
                    os.kill(p.pid, signal.SIGINT)
                except ProcessLookupError:
                    pass
        deadline = time.monotonic() + 8
        for p in procs:
            try:
                p.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


# ---------------------------------------------------------------------------------------------
# Recorded data.

def sim_time(fleet):
    t = fleet.services["sim"].status().get("sim_time_s")
    return t if isinstance(t, (int, float)) else -1.0


def wait_sim_time(fleet, t_s, timeout_s=240.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if fleet.mission_over.is_set():
            raise Failure(f"the mission ended before sim time {t_s} s")
        if sim_time(fleet) >= t_s:
            return sim_time(fleet)
        time.sleep(0.05)
    raise Failure(f"sim time {t_s} s not reached in {timeout_s:.0f} s (at {sim_time(fleet):.2f} s)")


def counters_of(service):
    return service.status().get("counters", {}) or {}


def final_counters(service):
    """Counters of the last incarnation's exit line (`key=value ...`)."""
    lines = [l for l in service.log_text().splitlines() if "state_ticks=" in l or "cycles=" in l]
    if not lines:
        return {}
    return {k: float(v) for k, v in re.findall(r"(\w+)=([-0-9.e]+)", lines[-1])}


def read_timeline(report):
    with open(os.path.join(report, "timeline.csv")) as f:
        rows = list(csv.DictReader(f))
    out = []
    for r in rows:
        v = [float(r[k]) for k in ("vx_mps", "vy_mps", "vz_mps")]
        out.append({"t": float(r["t_s"]), "x": float(r["x_m"]), "speed": math.sqrt(sum(c * c for c in v)),
                    "failsafe": r["failsafe"] == "1"})
    return out


def window(rows, t0, t1):
    return [r for r in rows if t0 <= r["t"] <= t1]


def check_mission(report, sim_rc):
    check(sim_rc == 0, f"the sim ended the mission cleanly (exit {sim_rc})")
    with open(os.path.join(report, "metrics.json")) as f:
        m = json.load(f)
    check(m["reached_goal"] is True, f"goal reached ({m['distance_m']:.1f} m in {m['duration_s']:.1f} s)")
    check(m["collisions"] == 0, f"zero collisions (min clearance {m['min_clearance_m']:.2f} m)")
    return m


def check_continuous(rows, m):
    ts = [r["t"] for r in rows]
    steps = [b - a for a, b in zip(ts, ts[1:])]
    check(ts[0] == 0.0 and all(abs(d - 0.05) < 1e-6 for d in steps),
          f"the timeline covers the flight from t = 0 every 0.05 s, no gap or repeat ({len(ts)} rows)")
    check(abs(ts[-1] - m["duration_s"]) < 0.1,
          f"metrics.json covers the whole flight (duration {m['duration_s']:.2f} s, last row {ts[-1]:.2f} s)")


def check_hover_then_progress(rows, t_fault, t_back, hover_from, label):
    """Speed near 0 over [hover_from, t_back] and progress after the fault ends."""
    w = window(rows, hover_from, t_back)
    check(len(w) >= 4, f"{label}: the timeline has {len(w)} rows in the hover window "
                        f"[{hover_from:.2f}, {t_back:.2f}] s")
    vmax = max(r["speed"] for r in w)
    before = window(rows, t_fault - 1.0, t_fault)
    v_before = max(r["speed"] for r in before) if before else float("nan")
    check(vmax < 0.2, f"{label}: the vehicle hovers (speed <= {vmax:.3f} m/s over "
                      f"[{hover_from:.2f}, {t_back:.2f}] s; {v_before:.2f} m/s before the fault)")
    check(all(r["failsafe"] for r in w), f"{label}: the follower's fail-safe held it there")
    after = window(rows, t_back, t_back + 15.0)
    dx = (after[-1]["x"] - after[0]["x"]) if after else 0.0
    check(dx > 3.0, f"{label}: it flies on afterwards ({dx:.1f} m in the 15 s after)")


# ---------------------------------------------------------------------------------------------
# The mission set-up.

def make_services(args, run_dir, hosts, placement, lockstep=False, env_extra=None):
    b = args.build
    exe = {n: os.path.join(b, "services", n, "node", f"trustfly-{n}") for n in ORDER + ["sim"]}
    for n, e in exe.items():
        if not os.access(e, os.X_OK):
            raise Failure(f"not built: {e}")
    common = ["--root", ROOT] + (["--lockstep"] if lockstep else [])
    report = os.path.join(run_dir, "report")
    args_of = {
        "perception": common,
        "trust": common,
        "planner": common + ["--method", METHOD],
        "operator": common + ["--pilot", f"synthetic:{PILOT}", "--seed", str(SEED)],
        "sim": ["--root", ROOT, "--forest", FOREST, "--seed", str(SEED),
                "--speed", "lockstep" if lockstep else "realtime", "--out", report,
                "--method", METHOD, "--pilot", str(PILOT), "--timeout-s", "150",
                "--wait-subscribers", "3", "--checkpoint", os.path.join(run_dir, "sim.checkpoint")],
    }
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(args.domain)
    env["TRUSTFLY_QOS_PROFILES"] = QOS
    if env_extra:
        env.update(env_extra)
    if env.get("TRUSTFLY_DDS_NETWORK") == "multihost":
        env.pop("ROS_LOCALHOST_ONLY", None)
    else:
        env["ROS_LOCALHOST_ONLY"] = "1"
    return {n: Service(n, exe[n], args_of[n], hosts[placement[n]], run_dir, env) for n in exe}


def need_root():
    if os.geteuid() != 0:
        log("skipped: needs root (network namespaces, iptables)")
        sys.exit(SKIP)
    for tool in ("ip", "iptables", "nsenter", "unshare"):
        if shutil.which(tool) is None:
            log(f"skipped: {tool} missing")
            sys.exit(SKIP)


# ---------------------------------------------------------------------------------------------
# Scenarios. Each gets (fleet, run_dir, net) after the sim is ready and returns when done.

def scenario_kill(fleet, report, net, args):
    schedule = [("perception", 5.0), ("trust", 10.0), ("operator", 15.0), ("planner", 20.0),
                ("sim", 27.0)]
    resumed_at = None
    for name, t in schedule:
        now = wait_sim_time(fleet, t)
        log(f"sim time {now:.2f} s")
        fleet.kill9(name)
        fleet.wait_restarted(name, 1)
    fleet.mission_over.wait(timeout=200)
    m = check_mission(report, fleet.sim_rc)
    for name, _ in schedule:
        s = fleet.services[name]
        codes = [rc for _, rc in s.exit_codes]
        check(s.restarts == 1 and codes == [-signal.SIGKILL],
              f"trustfly-{name} was killed (exit {codes}) and restarted {s.restarts} time(s)")
    sim_log = fleet.services["sim"].log_text()
    found = re.findall(r"resumed from .* at tick (\d+) \(t = ([0-9.]+) s", sim_log)
    check(len(found) == 1 and int(found[0][0]) > 2000,
          f"the restarted sim resumed the flight from its checkpoint ({found})")
    check_continuous(read_timeline(report), m)
    # The sim's first incarnation died with its counters: its log line tells.
    brakes = sim_log.count("braking to a hover")  # the plan watchdog's log line
    check(brakes >= 1, f"the planner's death made the vehicle brake ({brakes} watchdog brake(s))")


def fastdds_lock_abort(service):
    """Did every restart of `service` follow Fast DDS 2.9's interprocess lock timeout?"""
    return (service.restarts > 0 and
            service.log_text().count("Interprocess mutex timeout when locking") >= service.restarts)


def scenario_esdf(fleet, report, net, args):
    planner, perception, sim = (fleet.services[n] for n in ("planner", "perception", "sim"))
    t_stop = wait_sim_time(fleet, 10.0)
    before = counters_of(planner)
    log(f"SIGSTOP trustfly-perception at sim time {t_stop:.2f} s (6 s)")
    os.kill(perception.proc.pid, signal.SIGSTOP)
    time.sleep(1.0)
    mid = counters_of(sim)  # trajectories already in flight have arrived
    time.sleep(5.0)
    during, during_sim = counters_of(planner), counters_of(sim)
    t_back = sim_time(fleet)
    os.kill(perception.proc.pid, signal.SIGCONT)
    log(f"SIGCONT at sim time {t_back:.2f} s")
    fleet.mission_over.wait(timeout=200)
    m = check_mission(report, fleet.sim_rc)
    # Fast DDS 2.9 (docs/reliability.md, "A frozen peer"): a process frozen while it holds a lock
    # in a shared segment (the ESDF's data sharing) makes the peer waiting on that lock abort
    # after Fast DDS's interprocess lock timeout; once in ~20 runs, under CI load, the planner
    # aborted so (and perception after SIGCONT), and the restart loop took over. Accepted only in
    # that form, and the safety checks below hold either way.
    for s in (planner, perception):
        check(s.restarts == 0 or (s.restarts == 1 and fastdds_lock_abort(s)),
              f"trustfly-{s.name}: {s.restarts} restarts, each after Fast DDS's lock timeout "
              f"({s.exit_codes})" if s.restarts else f"trustfly-{s.name} ran through")
    if planner.restarts == 0:
        stale = during.get("stale_esdf", 0) - before.get("stale_esdf", 0)
        check(stale >= 80, f"the planner counted {stale} STALE_ESDF cycles while the ESDF was missing")
    else:  # the new planner's counters start at 0; it was down ~2-3 s of the 6 (CI: ~35 left)
        stale = during.get("stale_esdf", 0)
        check(stale >= 20, f"the restarted planner counted {stale} STALE_ESDF cycles without an ESDF")
    planned = during_sim.get("trajectories_applied", 0) - mid.get("trajectories_applied", 0)
    check(planned == 0, f"the sim applied {planned} trajectories planned while the ESDF was missing")
    check(m["stale_esdf_cycles"] >= stale, f"metrics.json records {m['stale_esdf_cycles']} stale cycles")
    # Trajectories last <= 2 s, then the follower brakes (~1.5 s from 1.6 m/s).
    check_hover_then_progress(read_timeline(report), t_stop, t_back, t_stop + 4.0, "ESDF gone")


def scenario_cut(fleet, report, net, args):
    t_cut = wait_sim_time(fleet, 10.0)
    log(f"compute host's bridge port down at sim time {t_cut:.2f} s (3 s)")
    net.set_port("compute", False)
    time.sleep(3.0)
    net.set_port("compute", True)
    t_back = sim_time(fleet)
    log(f"link back at sim time {t_back:.2f} s")
    fleet.mission_over.wait(timeout=200)
    m = check_mission(report, fleet.sim_rc)
    check(2.5 <= t_back - t_cut <= 4.0, f"the link was down for {t_back - t_cut:.2f} s of sim time")
    for n in ORDER + ["sim"]:
        check(fleet.services[n].restarts == 0, f"trustfly-{n} survived the cut without a restart")
    c = final_counters(fleet.services["sim"])
    check(c.get("watchdog_brakes", 0) >= 1,
          f"the silent planner made the vehicle brake (watchdog_brakes={c.get('watchdog_brakes')})")
    # Watchdog 0.5 s + braking from ~1.6 m/s to < 0.2 m/s in ~1.5 s.
    check_hover_then_progress(read_timeline(report), t_cut, t_back, t_cut + 2.3, "planner host cut")


def scenario_lossy(fleet, report, net, args):
    wait_sim_time(fleet, 1.0)
    stats = {}
    for i, name in enumerate(args.hosts):
        ifc = net.hosts[name][3]
        queue = 40 + args.domain % 10 * 2 + i
        stats[name] = os.path.join(os.path.dirname(report), f"nfq_{name}.json")
        p = subprocess.Popen(["ip", "netns", "exec", net.hosts[name][0], args.nfq_delay, "--queue",
                              str(queue), "--delay-ms", "50", "--stats", stats[name]],
                             stdout=subprocess.DEVNULL, start_new_session=True)
        args.helpers.append(p)
        # Inbound on the link only (sendto never fails): 20 % dropped, the rest held 50 ms.
        net.iptables(name, "-I", "INPUT", "1", "-i", ifc, "-m", "statistic", "--mode", "random",
                     "--probability", "0.2", "-j", "DROP")
        net.iptables(name, "-I", "INPUT", "2", "-i", ifc, "-j", "NFQUEUE", "--queue-num", str(queue),
                     "--queue-bypass")
    log("20 % loss and 50 ms delay in each direction between the hosts")
    fleet.mission_over.wait(timeout=240)
    counts = {}
    for name in args.hosts:
        out = net.iptables(name, "-L", "INPUT", "-v", "-n", "-x")
        drop = [l for l in out.splitlines() if "DROP" in l and "statistic" in l]
        queued = [l for l in out.splitlines() if "NFQUEUE" in l]
        counts[name] = (int(drop[0].split()[0]) if drop else 0, int(queued[0].split()[0]) if queued else 0)
    m = check_mission(report, fleet.sim_rc)
    for name, (dropped, passed) in counts.items():
        frac = dropped / max(1, dropped + passed)
        check(dropped > 100 and 0.14 < frac < 0.26,
              f"into {name}: {dropped} packets dropped, {passed} delayed ({100 * frac:.1f} % loss)")
        try:
            with open(stats[name]) as f:
                st = json.load(f)
        except (OSError, ValueError):
            st = {}
        check(st.get("released", 0) > 100 and st.get("delay_ms") == 50,
              f"into {name}: nfq_delay held {st.get('released')} packets 50 ms each "
              f"(up to {st.get('max_held')} at once)")
    for n in ORDER + ["sim"]:
        check(fleet.services[n].restarts == 0, f"trustfly-{n} ran through without a restart")


def compare_with_batch(report, batch_dir):
    """The comparison of fly_both_methods.sh --compare-batch (tests/system/mission_dds/
    compare_flights.py): every metric and timeline value but wall times and the pilot's trust."""
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..",
                                    "mission_dds"))
    import compare_flights
    return compare_flights.compare(report, batch_dir)


def scenario_resume(fleet, report, net, args):
    """The sim killed in a lockstep flight while the services hold the tick it had not
    committed; the restarted sim resends that tick, every service re-publishes what it sent for
    it (docs/loop.md "Restarts in lockstep"), and the flight is the uninterrupted one."""
    planner = fleet.services["planner"]
    t = wait_sim_time(fleet, 12.0, timeout_s=280)
    # Freeze the planner first: the sim then stops at a cycle tick n waiting for
    # PlannerStatus(n) after perception, trust and the operator have handled n, so the kill
    # always lands in the case that needs the rule (every service already handled the tick the
    # restarted sim resends). The planner finishes n after the kill, into the void.
    os.kill(planner.proc.pid, signal.SIGSTOP)
    time.sleep(1.0)
    log(f"planner frozen at sim time {t:.2f} s; the sim waits at {sim_time(fleet):.2f} s")
    fleet.kill9("sim")
    time.sleep(0.3)
    os.kill(planner.proc.pid, signal.SIGCONT)
    fleet.wait_restarted("sim", 1)
    fleet.mission_over.wait(timeout=280)
    m = check_mission(report, fleet.sim_rc)
    s = fleet.services["sim"]
    check(s.restarts == 1 and [rc for _, rc in s.exit_codes] == [-signal.SIGKILL],
          "the sim was killed once and restarted")
    found = re.findall(r"resumed from .* at tick (\d+)", s.log_text())
    check(len(found) == 1 and int(found[0]) >= 1000, f"it resumed at tick {found}")
    for n in ORDER:
        check(fleet.services[n].restarts == 0, f"trustfly-{n} ran through without a restart")
    # Each service saw the resent cycle tick once and answered it from what it had sent.
    expect = {"perception": ("clouds_repeated", "esdf_republished"),
              "trust": ("repeated_states", "republished"),
              "operator": ("repeated", "republished"),
              "planner": ("repeated_states", "republished")}
    for n, keys in expect.items():
        c = counters_of(fleet.services[n])
        check(all(c.get(k) == 1 for k in keys),
              f"trustfly-{n} re-published its output of the resent tick once "
              f"({', '.join(f'{k}={c.get(k)}' for k in keys)})")
    pc = counters_of(planner)
    check(pc.get("wait_timeouts") == 0 and pc.get("stale_esdf") == 0,
          f"the planner never waited out a timeout nor lacked an ESDF (wait_timeouts="
          f"{pc.get('wait_timeouts')}, stale_esdf={pc.get('stale_esdf')})")
    sc = final_counters(s)
    check(sc.get("status_wait_timeouts") == 0 and sc.get("trajectory_wait_timeouts") == 0
          and sc.get("trust_wait_timeouts") == 0,
          f"the restarted sim got every PlannerStatus, Trajectory and TrustState it waited for "
          f"({sc.get('status_wait_timeouts')} / {sc.get('trajectory_wait_timeouts')} / "
          f"{sc.get('trust_wait_timeouts')} timeouts)")
    check_continuous(read_timeline(report), m)
    # The uninterrupted reference: the batch flight of the same seed, which a lockstep
    # distributed flight equals exactly (docs/loop.md "Batch and distributed").
    batch_dir = os.path.join(os.path.dirname(report), "batch")
    exe = os.path.join(args.build, "services", "mission", "trustfly-mission")
    r = subprocess.run([exe, "--forest", FOREST, "--method", METHOD, "--pilot", str(PILOT),
                        "--seed", str(SEED), "--out", batch_dir, "--quiet"],
                       capture_output=True, text=True)
    check(r.returncode == 0, f"the batch flight ran (exit {r.returncode}) {r.stderr[-500:]}")
    d, b, problems, rows = compare_with_batch(report, batch_dir)
    check(not problems, "the resumed flight equals the uninterrupted batch flight in every metric "
                        f"and timeline value ({d['duration_s']:.2f} s, {d['distance_m']:.2f} m, "
                        f"{rows} rows){': ' + '; '.join(problems[:6]) if problems else ''}")


SCENARIOS = {
    "kill": (scenario_kill, False, False),      # (function, two hosts, lockstep)
    "cut": (scenario_cut, True, False),
    "lossy": (scenario_lossy, True, False),
    "esdf": (scenario_esdf, False, False),
    "resume": (scenario_resume, False, True),
}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scenario", choices=sorted(SCENARIOS))
    p.add_argument("--build", required=True, help="the build tree holding the services")
    p.add_argument("--domain", type=int, required=True, help="ROS_DOMAIN_ID of the mission")
    p.add_argument("--nfq-delay", help="the nfq_delay executable (lossy)")
    p.add_argument("--split", choices=["ground", "compute"], default="ground",
                   help="lossy: the lossy link leads to the pilot's ground station (default) or to "
                        "the compute host (perception, trust, planner; a known limit)")
    p.add_argument("--keep", help="keep the run directory here instead of a temporary one")
    args = p.parse_args()
    args.build = os.path.abspath(args.build)
    args.helpers = []
    fn, two_hosts, lockstep = SCENARIOS[args.scenario]
    if two_hosts:
        need_root()
        if args.scenario == "lossy" and not (args.nfq_delay and os.access(args.nfq_delay, os.X_OK)):
            log("skipped: nfq_delay not built (libnetfilter-queue-dev missing)")
            return SKIP
    run_dir = os.path.abspath(args.keep) if args.keep else tempfile.mkdtemp(prefix=f"faults-{args.scenario}-")
    if args.keep and os.path.exists(run_dir):
        shutil.rmtree(run_dir)
    for d in ("logs", "status", "report"):
        os.makedirs(os.path.join(run_dir, d), exist_ok=True)
    report = os.path.join(run_dir, "report")
    net, hosts, fleet = None, {}, None
    t0 = time.monotonic()
    rc = 1
    try:
        if two_hosts:
            # cut (and lossy --split compute): the planner's host "compute" holds perception,
            # trust and the planner. lossy: the pilot's ground station "ground" holds the
            # operator, everything else flies on "vehicle" (docs/reliability.md says why).
            other = "ground" if args.scenario == "lossy" and args.split == "ground" else "compute"
            net = Network(f"tf{args.domain}")
            net.down()  # leftovers of an interrupted run
            net.up(["vehicle", other])
            hosts = {h: Host(h, net.hosts[h][0]) for h in ("vehicle", other)}
            if other == "ground":
                placement = {n: "vehicle" for n in ORDER + ["sim"]}
                placement["operator"] = "ground"
            else:
                placement = {"sim": "vehicle", "operator": "vehicle", "perception": "compute",
                             "trust": "compute", "planner": "compute"}
            args.hosts = list(hosts)
            env_extra = {"TRUSTFLY_DDS_NETWORK": "multihost"}
        else:
            hosts = {"local": Host("local")}
            placement = {n: "local" for n in ORDER + ["sim"]}
            # The default profile: small samples over UDP loopback, never an SHM port listener
            # (a peer killed with -9 and restarted once hung such a listener or stayed
            # unmatched; docs/reliability.md, "Shared memory and restarts").
            env_extra = {}
        for h in hosts.values():
            h.start()
        fleet = Fleet(make_services(args, run_dir, hosts, placement, lockstep, env_extra))
        fleet.start()
        log(f"{args.scenario}: five services ready in {time.monotonic() - t0:.1f} s "
            f"({'two hosts' if two_hosts else 'one host'}, {'lockstep' if lockstep else 'realtime x1'})")
        fn(fleet, report, net, args)
        rc = 0
        log(f"PASS {args.scenario} in {time.monotonic() - t0:.0f} s")
    except Failure as e:
        log(f"FAIL {args.scenario}: {e}")
        for name, s in (fleet.services.items() if fleet else []):
            tail = "\n".join(s.log_text().splitlines()[-12:])
            print(f"---- {name} (restarts {s.restarts}, exits {s.exit_codes}) ----\n{tail}", flush=True)
        print(f"run directory: {run_dir}", flush=True)
        args.keep = args.keep or run_dir  # keep it for diagnosis
    finally:
        if fleet is not None:
            fleet.stop()
        for h in args.helpers:
            h.terminate()
            try:
                h.wait(timeout=3)
            except subprocess.TimeoutExpired:
                h.kill()
        for h in hosts.values():
            h.stop()
        if net is not None:
            net.down()
        if not args.keep:
            shutil.rmtree(run_dir, ignore_errors=True)
    return rc


if __name__ == "__main__":
    sys.exit(main())
