#!/usr/bin/env python3
"""Foxglove's own JavaScript client (live_client.cjs) on the bridge of a live realtime mission
flown with --pilot ros2: it decodes /trustfly/odom, /tf, /clock and /trustfly/trust with the
advertised schemas, sees the vehicle hold still while nothing is published, gets a status reply
to each bad input, and flies the vehicle forward by publishing /cmd_vel. Checked against the
mission's own records: the odometry it decoded equals timeline.csv, the bridge counted the bad
input, the mission ends with exit 0, 0 collisions and no service restarted.
    test_live_foxglove_client.py BUILD_DIR NPM_DIR
Exit 0 pass, 1 fail, 77 skip (no Node.js or no npm packages from bridge_dds.npm_install)."""
import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(HERE)))
sys.path.insert(0, os.path.join(ROOT, "tests", "tools"))
from script_checks import Failed, check, read_json, wait_for, stop  # noqa: E402

TIMEOUT_S = 40           # mission sim time (realtime: about as much wall time)
CLIENT_TIMEOUT_S = 75
TOPICS = ["/trustfly/odom", "/tf", "/clock", "/trustfly/trust"]
# Every topic comes at ≥ 20 Hz (odom, tf, clock 100 Hz at each state tick; trust 20 Hz, one per
# cycle tick, services/trust/README.md) and the client runs ≥ 17 s: 100 of each is well inside.
MIN_COUNT = 100
STILL_DRIFT_M = 0.3
MOVED_M = 5.0


def same(a, b):
    return abs(a - b) <= 1e-4 * max(abs(b), 1e-2)


def main():
    build, npm_dir = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    node = shutil.which("node")
    if node is None or not all(
            os.path.isdir(os.path.join(npm_dir, "node_modules", p))
            for p in ("@foxglove/ws-protocol", "@foxglove/rosmsg",
                      "@foxglove/rosmsg2-serialization", "ws")):
        print("SKIPPED: Node.js or the npm packages (bridge_dds.npm_install) are missing")
        return 77
    t0 = time.monotonic()
    out = tempfile.mkdtemp(prefix="tf-live-foxglove-")
    env = dict(os.environ, TRUSTFLY_BUILD_DIR=build)
    env.pop("ROS_DOMAIN_ID", None)
    log = tempfile.TemporaryFile("w+")
    fly = subprocess.Popen([sys.executable, os.path.join(ROOT, "orchestration", "trustfly"), "fly",
                            "--no-build", "--forest", "sparse", "--speed", "realtime",
                            "--pilot", "ros2", "--no-record", "--timeout-s", str(TIMEOUT_S),
                            "--out", out],
                           env=env, stdout=log, stderr=subprocess.STDOUT, text=True)
    try:
        url = wait_for(lambda: (read_json(os.path.join(out, "mission.json")) or {}).get("bridge"),
                       60, "the bridge's address in mission.json")
        cl = subprocess.run([node, os.path.join(HERE, "live_client.cjs"), npm_dir, url["url"],
                             str(CLIENT_TIMEOUT_S)],
                            capture_output=True, text=True, timeout=CLIENT_TIMEOUT_S + 15)
        lines = cl.stdout.strip().splitlines()
        check(lines, f"the client printed nothing (exit {cl.returncode}): {cl.stderr[-2000:]}")
        doc = json.loads(lines[-1])
        check(cl.returncode == 0 and "error" not in doc,
              f"the client exited {cl.returncode}: {doc.get('error')} {cl.stderr[-2000:]}")

        # What it decoded.
        for t in TOPICS:
            check(t in doc["channels"], f"{t} not advertised")
            check(doc["channels"][t]["encoding"] == "cdr" and
                  doc["channels"][t]["schemaEncoding"] == "ros2msg", f"{t}: {doc['channels'][t]}")
            check(doc["counts"][t] >= MIN_COUNT, f"{t}: {doc['counts'][t]} messages decoded")
        check(not doc["decode_errors"], f"decode errors: {doc['decode_errors'][:5]}")

        # Still, then moved.
        still, move = doc["still"], doc["move"]
        check(still["max_drift_m"] < STILL_DRIFT_M,
              f"x drifted {still['max_drift_m']:.3f} m with nothing published")
        check(move["moved_m"] >= MOVED_M,
              f"x grew {move['moved_m']:.2f} m in {move['seconds']} s of /cmd_vel")

        # A status reply (level 2) to every bad input, and the bridge counted them.
        for b in doc["bad_inputs"]:
            check(b["statuses"] and all(s.get("level") == 2 for s in b["statuses"]),
                  f"{b['what']}: status replies {b['statuses']}")
        check(not doc["statuses_after_valid_advertise"],
              f"a valid advertisement got {doc['statuses_after_valid_advertise']}")
        sent = len(doc["bad_inputs"])
        check(sent == 7, f"{sent} bad inputs sent")

        def bridge_counters():
            return ((read_json(os.path.join(out, "status", "bridge.json")) or {})
                    .get("counters", {}))
        try:  # the status file is rewritten periodically
            wait_for(lambda: bridge_counters().get("bad_input", 0) >= sent, 10, "bad_input counted")
        except Failed:
            pass
        counters = bridge_counters()
        check(counters.get("bad_input", 0) >= sent,
              f"the bridge counted bad_input {counters.get('bad_input')} of {sent} sent: {counters}")

        # The mission.
        fly.wait(timeout=TIMEOUT_S + 90)
        log.seek(0)
        output = log.read()
        check(fly.returncode == 0, f"fly exited {fly.returncode}:\n{output[-3000:]}")
        with open(os.path.join(out, "metrics.json")) as f:
            m = json.load(f)
        check(m["collisions"] == 0, f"{m['collisions']} collisions")
        sup = read_json(os.path.join(out, "supervisor.json"))
        check(sup and "bridge" in sup["services"], "no bridge in supervisor.json")
        for name, svc in sup["services"].items():
            check(svc["restarts"] == 0, f"{name} restarted {svc['restarts']} times")

        # The decoded odometry equals the mission's timeline (rows at the 20 Hz cycle ticks).
        with open(os.path.join(out, "timeline.csv")) as f:
            rows = [(float(r["t_s"]), float(r["x_m"])) for r in csv.DictReader(f)]
        by_tick = {round(t * 1000): x for t, x in rows}   # ms
        matched = 0
        for sec, nsec, x in doc["odom"]:
            t_ms = sec * 1000 + nsec / 1e6
            key = round(t_ms)
            if abs(t_ms - key) > 1e-3 or key not in by_tick:
                continue
            check(same(x, by_tick[key]),
                  f"odometry at t={t_ms / 1000:.3f} s: x {x!r}, timeline x_m {by_tick[key]!r}")
            matched += 1
        check(matched >= len(doc["odom"]) // 5 - 5,
              f"only {matched} of {len(doc['odom'])} odometry samples fall on a timeline row")

        statuses = "; ".join(f"{b['what']}: {b['statuses'][0]['message'][:60]!r}"
                             for b in doc["bad_inputs"])
        bad = {k: v for k, v in counters.items() if k.startswith("bad_") and v}
        print(f"pass: {doc['counts']} decoded; still drift {still['max_drift_m']:.3f} m; moved "
              f"{move['moved_m']:.2f} m in {move['seconds']} s; {matched} odometry samples equal "
              f"timeline.csv; statuses: {statuses}; bridge counters {bad}; "
              f"mission {m['duration_s']:.1f} s, 0 collisions, 0 restarts; "
              f"wall {time.monotonic() - t0:.1f} s")
        return 0
    except Failed as e:
        print(f"FAIL: {e}")
        return 1
    finally:
        stop(fly)
        log.close()
        shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
