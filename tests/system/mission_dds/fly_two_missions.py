#!/usr/bin/env python3
"""System test: two missions on one machine, each on a DDS domain of its own.

Starts two `orchestration/trustfly fly --no-build --forest sparse` (trust-aware, synthetic pilot
1, seed 1, lockstep) at the same moment with neither --domain nor ROS_DOMAIN_ID, and checks:
  - each picked a free domain, printed it ("domain N (free; join with ROS_DOMAIN_ID=N)") and
    wrote it to its report folder (mission.json, supervisor.json), its services ran on it, and
    the two domains differ;
  - while both fly, a third `fly --domain N` and `ROS_DOMAIN_ID=N fly` on the first one's domain,
    and `up orchestration/launch/mission.yaml --domain N`, are refused at once with exit code 2
    and a message naming the running mission (pid, forest/method/pilot, start, run dir), how to
    join it and a free domain to use instead; none of them starts anything;
  - both flights are clean (goal reached, 0 collisions) and each equals the batch flight of the
    same seed (trustfly-mission) in every metric and timeline value but wall times
    (compare_flights.py: a lockstep distributed flight is the batch flight bit for bit), so the
    operator input counts match too and neither mission saw the other's samples;
  - both domain locks are released when the missions end.

  fly_two_missions.py BUILD_DIR      exit 0 pass, 1 fail
"""
import os
import re
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(HERE)))
sys.path.insert(0, os.path.join(ROOT, "orchestration"))
sys.path.insert(0, os.path.join(ROOT, "tests", "tools"))
sys.path.insert(0, HERE)
from supervisor import domains  # noqa: E402
import compare_flights  # noqa: E402
from script_checks import Failed, check, read_json, wait_for  # noqa: E402

TRUSTFLY = os.path.join(ROOT, "orchestration", "trustfly")
PY = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else sys.executable
FLIGHT = ["--forest", "sparse", "--method", "trust-aware", "--pilot", "synthetic:1", "--seed", "1"]
FLIGHT_TIMEOUT_S = 480


def refused(cmd, env, what, domain, holder_pid, holder_dir, other_domains):
    """Runs a command that must be refused at once; returns its wall time."""
    t0 = time.monotonic()
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=60)
    wall = time.monotonic() - t0
    out = r.stdout + r.stderr
    check(r.returncode == 2, f"{what}: exit code {r.returncode}, expected 2:\n{out}")
    check(wall < 20.0, f"{what}: took {wall:.1f} s to refuse")
    for text in (f"DDS domain {domain} is held by a running trustfly mission",
                 f"pid {holder_pid} (fly: sparse forest, trust-aware, pilot synthetic:1, seed 1,",
                 "started 20", f"run dir {holder_dir}", f"ROS_DOMAIN_ID={domain} ros2 topic list"):
        check(text in out, f"{what}: the message lacks '{text}':\n{out}")
    m = re.search(r"(--domain |ROS_DOMAIN_ID=)(\d+)`? \(\d+ is free now\)", out)
    check(m is not None, f"{what}: no free domain suggested:\n{out}")
    check(int(m.group(2)) not in other_domains,
          f"{what}: suggested domain {m.group(2)} is one of the running missions'")
    return wall


def main(argv):
    build = os.path.abspath(argv[1] if len(argv) > 1 else os.path.join(ROOT, "build"))
    env = {k: v for k, v in os.environ.items() if k != "ROS_DOMAIN_ID"}
    env["TRUSTFLY_BUILD_DIR"] = build
    env.setdefault("ROS_LOCALHOST_ONLY", "1")
    work = tempfile.mkdtemp(prefix="trustfly-two-missions-")
    procs = []
    try:
        t0 = time.monotonic()
        batch = os.path.join(work, "batch")
        r = subprocess.run([os.path.join(build, "services", "mission", "trustfly-mission"),
                            "--forest", "sparse", "--method", "trust-aware", "--pilot", "1",
                            "--seed", "1", "--out", batch, "--quiet"],
                           capture_output=True, text=True, timeout=300)
        check(r.returncode == 0, f"batch flight exited {r.returncode}:\n{r.stdout}{r.stderr}")
        batch_s = time.monotonic() - t0

        # Two missions at the same moment, default flags (no domain given).
        t1 = time.monotonic()
        dirs = [os.path.join(work, name) for name in ("a", "b")]
        logs = [open(os.path.join(work, f"{name}.log"), "w") for name in ("a", "b")]
        for d, logf in zip(dirs, logs):
            procs.append(subprocess.Popen([PY, TRUSTFLY, "fly", "--no-build", *FLIGHT,
                                           "--out", d], env=env, stdout=logf,
                                          stderr=subprocess.STDOUT))
        missions = [wait_for(lambda d=d: read_json(os.path.join(d, "mission.json")), 60,
                             f"{d}/mission.json") for d in dirs]
        doms = [m["domain"] for m in missions]
        check(doms[0] != doms[1], f"both missions on domain {doms[0]}")
        for m, p in zip(missions, procs):
            check(m["domain_source"] == "free", f"domain source {m['domain_source']}")
            check(m["domain"] in domains.AUTO_DOMAINS, f"domain {m['domain']} not auto")
            check(m["pid"] == p.pid, f"mission.json pid {m['pid']} != fly pid {p.pid}")
            h = domains.holder(m["domain"])
            check(h and h.get("pid") == p.pid, f"lock of domain {m['domain']}: {h}")

        # A third mission on the first one's domain is refused, by flag, environment and `up`.
        walls = []
        walls.append(refused([PY, TRUSTFLY, "fly", "--no-build", "--forest", "sparse", "--domain",
                              str(doms[0]), "--out", os.path.join(work, "refused-flag")], env,
                             "fly --domain", doms[0], procs[0].pid, dirs[0], doms))
        walls.append(refused([PY, TRUSTFLY, "fly", "--no-build", "--forest", "sparse", "--out",
                              os.path.join(work, "refused-env")],
                             dict(env, ROS_DOMAIN_ID=str(doms[0])), "ROS_DOMAIN_ID fly", doms[0],
                             procs[0].pid, dirs[0], doms))
        walls.append(refused([PY, TRUSTFLY, "up", os.path.join(ROOT, "orchestration", "launch",
                                                               "mission.yaml"),
                              "--set", "forest=sparse", "--domain", str(doms[0]), "--run-dir",
                              os.path.join(work, "refused-up")], env, "up --domain", doms[0],
                             procs[0].pid, dirs[0], doms))
        for name in ("refused-flag", "refused-env"):
            check(not os.path.exists(os.path.join(work, name)), f"{name}: report folder made")
        check(not os.path.exists(os.path.join(work, "refused-up", "supervisor.json")),
              "refused up wrote supervisor.json")
        check(all(p.poll() is None for p in procs), "a mission ended while being refused")

        rcs = []
        for p in procs:
            try:
                rcs.append(p.wait(timeout=FLIGHT_TIMEOUT_S))
            except subprocess.TimeoutExpired:
                raise Failed(f"mission pid {p.pid} not done after {FLIGHT_TIMEOUT_S} s")
        missions_s = time.monotonic() - t1
        for f in logs:
            f.close()
        results = []
        for name, d, rc, dom in zip("ab", dirs, rcs, doms):
            with open(os.path.join(work, f"{name}.log")) as f:
                out = f.read()
            check(rc == 0, f"mission {name} exited {rc}:\n{out[-3000:]}")
            check(f"domain {dom} (free; join with ROS_DOMAIN_ID={dom})" in out,
                  f"mission {name} did not print its domain:\n{out[:2000]}")
            check(f"DDS domain        {dom}" in out, f"mission {name}: domain not in the summary")
            sup = read_json(os.path.join(d, "supervisor.json"))
            check(sup["domain_id"] == dom and sup["domain_source"] == "free",
                  f"supervisor.json domain {sup['domain_id']} ({sup['domain_source']})")
            mission = read_json(os.path.join(d, "mission.json"))
            check(mission["domain"] == dom and mission["exit_code"] == 0,
                  f"mission.json after the flight: {mission}")
            with open(os.path.join(d, "logs", "perception.log")) as f:
                check(f"trustfly-perception: domain {dom}," in f.read(),
                      f"mission {name}: perception did not run on domain {dom}")
            m, b, problems, rows = compare_flights.compare(d, batch)
            check(m["reached_goal"] is True and m["collisions"] == 0,
                  f"mission {name}: reached_goal={m['reached_goal']} collisions={m['collisions']}")
            check(m["num_inputs"] > 0 and m["num_inputs"] == b["num_inputs"],
                  f"mission {name}: {m['num_inputs']} inputs, batch {b['num_inputs']}")
            check(not problems, f"mission {name} differs from the batch flight: "
                  + "; ".join(problems[:6]))
            h = domains.holder(dom)
            check(h is None or h.get("pid") not in (p.pid for p in procs),
                  f"domain {dom} still locked by its mission: {h}")
            results.append(f"{name}: domain {dom}, {m['duration_s']:.2f} s, {m['distance_m']:.2f} m, "
                           f"{m['num_inputs']} inputs, {rows} rows = batch")
        print("PASS two missions at once: " + "; ".join(results))
        print(f"PASS third mission on domain {doms[0]} refused (exit 2) by fly --domain, "
              f"ROS_DOMAIN_ID and up --domain in {', '.join(f'{w:.1f}' for w in walls)} s")
        print(f"wall: batch {batch_s:.1f} s, both missions {missions_s:.1f} s")
        print("two missions: 2 passed, 0 failed")
        return 0
    except Failed as e:
        print(f"FAIL: {e}")
        for name in ("a", "b"):
            path = os.path.join(work, f"{name}.log")
            if os.path.exists(path):
                with open(path) as f:
                    print(f"---- mission {name} (last lines)\n" + "".join(f.readlines()[-25:]))
        print("two missions: 0 passed, 1 failed")
        return 1
    finally:
        for p in procs:
            if p.poll() is None:
                p.terminate()
                try:
                    p.wait(timeout=60)
                except subprocess.TimeoutExpired:
                    p.kill()
        subprocess.run(["rm", "-rf", work])


if __name__ == "__main__":
    sys.exit(main(sys.argv))
