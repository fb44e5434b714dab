"""`status` and `down`: read a run dir, print the table (the ISSUES column lists non-zero
reject, drop and timeout counters), stop a supervisor or clean up after a killed one."""
import glob
import json
import os
import re
import signal
import sys
import time

from . import netemu
from .runner import describe_exit, pid_alive, read_json, write_json_atomically

# Loop-health counters (the first two a service has) and the counters that say something went
# wrong (shown when non-zero).
LOOP_KEYS = ("cycles", "cycle_ticks", "integrated", "updates", "esdf_published", "published")
PROBLEM_COUNTER_RE = re.compile(r"reject|malformed|drop|fail|timeout|overflow|oversize|"
                                r"missing|stale|bad_|non_finite|(^|_)late($|_)|out_of")


def default_run_dir(root, launch_name):
    return os.path.join(root, "out", f"run-{launch_name}")


def find_run_dir(root, given):
    """--run-dir if given; else the one out/run-* whose supervisor runs; else the newest."""
    if given:
        return os.path.abspath(given)
    dirs = [os.path.dirname(p) for p in glob.glob(os.path.join(root, "out", "run-*",
                                                               "supervisor.json"))]
    live = [d for d in dirs if supervisor_pid(d)]
    if len(live) == 1:
        return live[0]
    if len(live) > 1:
        no_run_dir("several supervisors run; pick one with --run-dir: " + ", ".join(sorted(live)))
    if dirs:
        return max(dirs, key=lambda d: os.path.getmtime(os.path.join(d, "supervisor.json")))
    no_run_dir(f"no run dir under {os.path.join(root, 'out')}; give --run-dir")


def no_run_dir(msg):
    print(f"[supervisor] {msg}", file=sys.stderr, flush=True)
    raise SystemExit(2)


def supervisor_pid(run_dir):
    try:
        with open(os.path.join(run_dir, "supervisor.pid"), encoding="utf-8") as f:
            pid = int(f.read().strip())
    except (OSError, ValueError):
        return None
    return pid if pid_alive(pid) else None


def proc_alive(pid):
    if not pid:
        return False
    try:
        os.kill(pid, 0)
    except OSError:
        return False
    try:   # a zombie is not alive
        with open(f"/proc/{pid}/stat", encoding="utf-8") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def signal_group(pid, sig):
    try:
        os.killpg(pid, sig)
    except OSError:
        try:
            os.kill(pid, sig)
        except OSError:
            pass


def cmdline_has(pid, word):
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            return word in f.read().decode(errors="replace")
    except OSError:
        return False


def collect(run_dir):
    """supervisor.json with each service's own status file under "status" and the live facts
    (uptime_s, supervisor_alive) added; None if there is no supervisor.json."""
    doc = read_json(os.path.join(run_dir, "supervisor.json"))
    if doc is None:
        return None
    now = time.time()
    doc["run_dir"] = run_dir
    doc["supervisor_alive"] = supervisor_pid(run_dir) is not None
    if not doc["supervisor_alive"] and doc.get("state") in ("starting", "running", "stopping"):
        doc["state"] = f"gone (was {doc['state']})"
    for name, s in doc.get("services", {}).items():
        alive = proc_alive(s.get("pid"))
        if alive and not doc["supervisor_alive"]:
            s["state"] = "orphaned"          # runs without its supervisor: `down` stops it
        s["uptime_s"] = (now - s["started_at"]) if alive and s.get("started_at") else None
        s["status"] = read_json(s["status_file"]) if s.get("status_file") else None
    return doc


def fmt_duration(s):
    if s is None:
        return "-"
    if s < 120:
        return f"{s:.1f} s"
    return f"{int(s // 60)} min {int(s % 60):02d} s"


def table(doc):
    net = doc.get("network") or {}
    where = ("loopback" if net.get("kind") != "emulated" else
             f"{len(net.get('hosts') or {})} emulated hosts, discovery {net.get('discovery')}")
    up = time.time() - doc["started_at"] if doc.get("started_at") else None
    lines = [f"trustfly supervisor: {doc['launch']['name']} (pid {doc.get('pid')}) "
             f"{doc.get('state')}, {fmt_duration(up) if doc['supervisor_alive'] else 'ended'}, "
             f"domain {doc.get('domain_id')}, {where}"]
    if doc.get("exit_code") is not None:
        lines.append(f"  exit code {doc['exit_code']}" + (f": {doc['reason']}" if doc.get("reason")
                                                          else ""))
    rows = [("SERVICE", "HOST", "STATE", "PID", "RESTARTS", "UPTIME", "SIM TIME", "LOOP",
             "ISSUES")]
    for name, s in doc.get("services", {}).items():
        st = s.get("status") or {}
        counters = st.get("counters") or {}
        loop = " ".join([f"{k}={counters[k]}" for k in LOOP_KEYS if k in counters][:2]) or "-"
        problems = [f"{k}={v}" for k, v in counters.items()
                    if PROBLEM_COUNTER_RE.search(k) and isinstance(v, (int, float)) and v]
        if st.get("detail"):
            problems.append(f"detail: {st['detail']}")
        if s.get("state") == "starting" and s.get("waiting_for"):
            problems.append(f"waiting for {s['waiting_for']}")
        if s.get("state") in ("failed", "restarting") and s.get("exit_codes"):
            problems.append(describe_exit(s["exit_codes"][-1]))
        sim = st.get("sim_time_s")
        state = s.get("state", "?")
        if not doc["supervisor_alive"] and state in ("starting", "ready", "restarting"):
            state = "gone"
        rows.append((name, s.get("host", "local"), state,
                     str(s["pid"]) if s.get("pid") and s.get("uptime_s") is not None else "-",
                     f"{s.get('restarts', 0)}/{s.get('restart_budget', '?')}",
                     fmt_duration(s.get("uptime_s")),
                     f"{sim:.2f} s" if isinstance(sim, (int, float)) else "-",
                     loop, ", ".join(problems) or "-"))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]) - 1)]
    for r in rows:
        lines.append("  ".join(c.ljust(w) for c, w in zip(r, widths)) + "  " + r[-1])
    return "\n".join(lines)


def cmd_status(run_dir, as_json):
    """0: the supervisor runs and every service is ready; 1: anything else; 2: no run dir."""
    doc = collect(run_dir)
    if doc is None:
        print(f"[supervisor] no supervisor.json in {run_dir}")
        return 2
    if as_json:
        print(json.dumps(doc, indent=1))
    else:
        print(table(doc))
    ok = doc["supervisor_alive"] and doc.get("state") == "running" and all(
        s.get("state") == "ready" for s in doc.get("services", {}).values())
    return 0 if ok else 1


def cmd_down(run_dir, timeout_s=None):
    """SIGTERM to the supervisor, wait, then clean up whatever is left (services of a killed
    supervisor, its namespaces). 0: nothing runs any more; 1: something could not be stopped."""
    doc = read_json(os.path.join(run_dir, "supervisor.json")) or {}
    pid = supervisor_pid(run_dir)
    if pid:
        grace = 10.0
        try:
            from .launch import load
            grace = load(doc["launch"]["file"], doc["launch"].get("params")).grace_s
        except Exception:
            pass
        wait_s = timeout_s if timeout_s is not None else grace + 10.0
        print(f"[supervisor] stopping supervisor pid {pid} ({run_dir})", flush=True)
        os.kill(pid, signal.SIGTERM)
        deadline = time.monotonic() + wait_s
        while pid_alive(pid) and time.monotonic() < deadline:
            time.sleep(0.1)
        if pid_alive(pid):
            print(f"[supervisor] pid {pid} still runs after {wait_s:g} s; SIGKILL", flush=True)
            os.kill(pid, signal.SIGKILL)
            time.sleep(0.2)
        doc = read_json(os.path.join(run_dir, "supervisor.json")) or doc
    else:
        print(f"[supervisor] no supervisor runs in {run_dir}", flush=True)
    orphans = []
    for name, s in (doc.get("services") or {}).items():
        spid = s.get("pid")
        if s.get("state") in ("stopped", "failed") or not proc_alive(spid):
            continue
        if s.get("command") and not cmdline_has(spid, os.path.basename(s["command"][0])):
            continue   # the pid was reused by something else
        print(f"[supervisor] {name} (pid {spid}) still runs without its supervisor; SIGINT",
              flush=True)
        signal_group(spid, signal.SIGINT)
        orphans.append((name, spid))
    deadline = time.monotonic() + 10.0
    while any(proc_alive(p) for _, p in orphans) and time.monotonic() < deadline:
        time.sleep(0.1)
    left = 0
    for name, spid in orphans:
        if proc_alive(spid):
            print(f"[supervisor] {name} (pid {spid}) did not stop; SIGKILL", flush=True)
            signal_group(spid, signal.SIGKILL)
            time.sleep(0.2)
            left += proc_alive(spid)
        if doc.get("services", {}).get(name):
            doc["services"][name].update(state="stopped", pid=None)
    net = doc.get("network") or {}
    if net.get("kind") == "emulated":
        netemu.teardown(net)
    try:
        os.unlink(os.path.join(run_dir, "supervisor.pid"))
    except OSError:
        pass
    if doc.get("state") in ("starting", "running", "stopping"):   # its supervisor was killed
        doc.update(state="stopped", reason=f"the supervisor was gone; `down` stopped "
                   f"{len(orphans)} services and removed its network")
        write_json_atomically(os.path.join(run_dir, "supervisor.json"), doc)
    if doc.get("state"):
        print(f"[supervisor] {doc['launch']['name']}: {doc.get('state')}"
              + (f" (exit code {doc['exit_code']}: {doc.get('reason')})"
                 if doc.get("exit_code") is not None else ""), flush=True)
    return 1 if left else 0
