#!/usr/bin/env python3
"""The bridge is not mission-critical: killed (SIGKILL) during a live realtime mission, it is
restarted by the supervisor, serves again on a port it prints and records, and the mission flies
to its end unaffected (exit 0, 0 collisions, every other service started once).
    test_bridge_restart.py BUILD_DIR
Exit 0 pass, 1 fail."""
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(HERE)))
sys.path.insert(0, os.path.join(ROOT, "tests", "tools"))
from script_checks import Failed, check, read_json, wait_for, stop  # noqa: E402

TIMEOUT_S = 14


def bridge(out):
    doc = read_json(os.path.join(out, "supervisor.json"))
    return (doc or {}).get("services", {}).get("bridge")


def port_open(port):
    with socket.socket() as s:
        s.settimeout(0.5)
        return s.connect_ex(("127.0.0.1", port)) == 0


def main():
    build = os.path.abspath(sys.argv[1])
    out = tempfile.mkdtemp(prefix="tf-bridge-restart-")
    env = dict(os.environ, TRUSTFLY_BUILD_DIR=build)
    env.pop("ROS_DOMAIN_ID", None)
    fly = subprocess.Popen([sys.executable, os.path.join(ROOT, "orchestration", "trustfly"), "fly",
                            "--no-build", "--forest", "sparse", "--speed", "realtime",
                            "--no-record", "--timeout-s", str(TIMEOUT_S), "--out", out],
                           env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        first = wait_for(lambda: (bridge(out) or {}).get("state") == "ready" and bridge(out),
                         60, "the bridge ready")
        url = wait_for(lambda: (read_json(os.path.join(out, "mission.json")) or {}).get("bridge"),
                       10, "the bridge's address in mission.json")
        check(port_open(url["port"]), f"nothing listens on {url}")
        wait_for(lambda: ((read_json(os.path.join(out, "status", "sim.json")) or {})
                          .get("sim_time_s") or 0) > 2.0, 30, "2 s of sim time")
        os.kill(first["pid"], signal.SIGKILL)
        again = wait_for(lambda: (bridge(out) or {}).get("restarts") == 1 and
                         bridge(out)["state"] == "ready" and bridge(out), 30,
                         "the bridge restarted and ready")
        check(again["pid"] != first["pid"], "the same bridge process")
        url2 = (read_json(os.path.join(out, "mission.json")) or {}).get("bridge")
        check(url2 and port_open(url2["port"]), f"the restarted bridge does not listen ({url2})")
        output, _ = fly.communicate(timeout=TIMEOUT_S * 3 + 120)
        check(fly.returncode == 0, f"fly exited {fly.returncode}:\n{output[-3000:]}")
        check("bridge killed by SIGKILL; restart 1" in output, "no restart in fly's output")
        doc = read_json(os.path.join(out, "supervisor.json"))
        for name, svc in doc["services"].items():
            if name != "bridge":
                check(svc["restarts"] == 0, f"{name} restarted {svc['restarts']} times")
        with open(os.path.join(out, "metrics.json")) as f:
            m = json.load(f)
        check(m["collisions"] == 0 and m["duration_s"] >= TIMEOUT_S - 0.1,
              f"metrics {m['collisions']} collisions, {m['duration_s']} s")
        print(f"pass: bridge on {url['port']}, killed, restarted on {url2['port']}; the mission "
              f"flew {m['duration_s']:.1f} s, {m['distance_m']:.1f} m, 0 collisions")
        return 0
    except Failed as e:
        print(f"FAIL: {e}")
        return 1
    finally:
        stop(fly)
        shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
