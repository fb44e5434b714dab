#!/usr/bin/env python3
"""System test: a `fly --secure` mission through the five real services (docs/security.md).

Flies `orchestration/trustfly fly --no-build --secure --no-bridge --forest sparse` (trust-aware,
synthetic pilot 1, seed 1, lockstep, cut at 20 s of sim time) on a free DDS domain and checks:
  - fly exits 0 and the supervisor recorded a completed run with every service exiting 0;
  - 0 collisions and progress (more than MIN_DISTANCE_M flown, operator inputs counted);
  - the report holds the material fly made (security/<identity>/ for the five services), and
    each service's log says its participant ran secured with its own identity from that folder
    ("trustfly: DDS Security on for 'trustfly-<svc>': identity '<svc>' (<out>/security)") --
    with allow_unauthenticated_participants false, any match between them was authenticated;
  - no service log holds a security error: no Fast DDS SECURITY log entry, no preflight or
    participant refusal, no config error.

  fly_secure_mission.py BUILD_DIR      exit 0 pass, 1 fail
"""
import os
import re
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(HERE)))
sys.path.insert(0, os.path.join(ROOT, "tests", "tools"))
from script_checks import Failed, check, read_json  # noqa: E402

TRUSTFLY = os.path.join(ROOT, "orchestration", "trustfly")
SERVICES = ("perception", "trust", "planner", "operator", "sim")
SIM_TIMEOUT_S = 20          # sim seconds flown before the sim ends the mission
FLY_WALL_LIMIT_S = 300      # the whole fly, start-up and make_security.sh included
MIN_DISTANCE_M = 10.0       # 28.6 m in 20 s on this flight; a stalled loop flies ~0
ANSI = re.compile(r"\x1b\[[0-9;]*m")  # Fast DDS colours its log lines
SECURITY_ERRORS = (
    re.compile(r"\[SECURITY\b"),                 # any Fast DDS security log entry (Error level)
    re.compile(r"config error"),                 # the preflight / DdsConfigError (exit 2)
    re.compile(r"DDS Security identity .* was refused"),
    re.compile(r"cannot create DDS participant"),
)


def fly(build, out_dir, log_path):
    env = {k: v for k, v in os.environ.items()
           if k not in ("ROS_DOMAIN_ID", "TRUSTFLY_DDS_SECURITY_DIR", "TRUSTFLY_DDS_IDENTITY")}
    env["TRUSTFLY_BUILD_DIR"] = build
    env.setdefault("ROS_LOCALHOST_ONLY", "1")
    cmd = [TRUSTFLY, "fly", "--no-build", "--secure", "--no-bridge", "--forest", "sparse",
           "--method", "trust-aware", "--pilot", "synthetic:1", "--seed", "1",
           "--speed", "lockstep", "--timeout-s", str(SIM_TIMEOUT_S), "--out", out_dir]
    t0 = time.monotonic()
    with open(log_path, "w") as logf:
        rc = subprocess.run(cmd, env=env, stdout=logf, stderr=subprocess.STDOUT,
                            timeout=FLY_WALL_LIMIT_S).returncode
    return rc, time.monotonic() - t0


def tail(path, n=30):
    try:
        with open(path, errors="replace") as f:
            return "".join(f.readlines()[-n:])
    except OSError:
        return ""


def main():
    build = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build"))
    with tempfile.TemporaryDirectory(prefix="trustfly_secure_mission_") as work:
        out = os.path.join(work, "fly")
        log_path = os.path.join(work, "fly.log")
        try:
            rc, wall = fly(build, out, log_path)
            check(rc == 0, f"fly --secure exited {rc}:\n{tail(log_path)}")

            sup = read_json(os.path.join(out, "supervisor.json")) or {}
            check(sup.get("state") == "completed" and sup.get("exit_code") == 0,
                  f"supervisor: state {sup.get('state')}, exit code {sup.get('exit_code')}")
            for svc in SERVICES:
                codes = (sup.get("services", {}).get(svc) or {}).get("exit_codes")
                check(codes == [0], f"{svc}: exit codes {codes} (expected one clean run)")

            m = read_json(os.path.join(out, "metrics.json"))
            check(m is not None, "no metrics.json")
            check(m["collisions"] == 0, f"{m['collisions']} collisions")
            check(m["distance_m"] > MIN_DISTANCE_M,
                  f"only {m['distance_m']:.1f} m flown (expected > {MIN_DISTANCE_M} m)")
            check(m["num_inputs"] > 0, "no operator inputs")

            sec = os.path.join(out, "security")
            for svc in SERVICES:
                for f in ("cert.pem", "key.pem", "governance.p7s", "permissions.p7s"):
                    check(os.path.isfile(os.path.join(sec, svc, f)),
                          f"report: {os.path.join('security', svc, f)} missing")
                log = os.path.join(out, "logs", f"{svc}.log")
                with open(log, errors="replace") as f:
                    text = ANSI.sub("", f.read())
                on = (f"trustfly: DDS Security on for 'trustfly-{svc}': identity '{svc}' "
                      f"({sec})")
                check(on in text, f"{svc}: its log does not say '{on}':\n{tail(log)}")
                for line in text.splitlines():
                    check(not any(p.search(line) for p in SECURITY_ERRORS),
                          f"{svc}: security error in its log: {line[:300]}")
        except (Failed, subprocess.TimeoutExpired) as e:
            print(f"FAIL secure mission: {e}")
            return 1
        print(f"PASS secure mission: {m['distance_m']:.1f} m in {m['duration_s']:.1f} s of sim "
              f"time, 0 collisions, {m['num_inputs']} inputs, 5 services secured; "
              f"wall {wall:.1f} s")
        return 0


if __name__ == "__main__":
    sys.exit(main())
