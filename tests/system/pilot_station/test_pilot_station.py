#!/usr/bin/env python3
"""The pilot station flown in a browser during a live mission.

Starts `orchestration/trustfly fly --pilot web` (sparse forest, real time, the bridge serving the
page), waits for its `pilot station: http://...` line, and has drive_station.cjs fly the page in
Debian's chromium (headless, WebGL on SwiftShader) through puppeteer-core. Then it ends the
mission (SIGINT to the sim: a clean stop that writes the report) and checks that
  - ?study=1 hides the trust and the method, and the plain page shows the method;
  - the page renders: a first frame, a screenshot of the 3-D view that is not blank, and one that
    changes as the vehicle moves; its frame rate is reported;
  - W held (real keydown, no keyup until the vehicle is there) flew >= 10 m in +x, and a gamepad
    (navigator.getGamepads stubbed, deadman held), taking over from the key, >= 10 m more;
  - metrics.json's num_inputs equals what trustfly-operator's input counter makes of the
    distinct commands the page logged as sent (a change of the held command beyond
    operator.yaml's dead band, after its clamping; a silence longer than cmd_vel
    .silence_timeout_s centres the held command without counting). The silences are the page's
    own (after a zero, and after it closed) plus any the operator saw while the page kept
    sending (a Twist delayed past the timeout on a loaded machine: its silence_timeouts counter
    says how many), each of which makes the next Twist of a held command count again;
  - releasing the deadman, unplugging the gamepad and closing the page each bring the commanded
    forward speed (timeline.csv cmd_vx_mps) to 0 within silence_timeout_s + 0.5 s.
    test_pilot_station.py BUILD_DIR NPM_DIR
Exit 0 pass, 1 fail, 77 skipped (no chromium, Node.js, puppeteer-core or station bundle)."""
import csv
import json
import os
import queue
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(HERE)))
sys.path.insert(0, os.path.join(ROOT, "tests", "tools"))
from script_checks import Failed, check, read_json, wait_for, stop  # noqa: E402

TIMEOUT_S = 200        # sim seconds; the test ends the mission itself once the page is done
BRIDGE_PORT = 28830    # above the default 8765, so a bridge a user runs is left alone
MARGIN_S = 0.5         # beyond silence_timeout_s: DDS, the 20 Hz loop and the 20 Hz timeline


def skip(why):
    print(f"SKIPPED: {why}")
    return 77


def operator_rules():
    import yaml
    with open(os.path.join(ROOT, "services", "operator", "config", "operator.yaml")) as f:
        op = yaml.safe_load(f)["operator"]
    return op["limits"], op["dead_band"], op["cmd_vel"]["silence_timeout_s"]


def expected_inputs(log, limits, dead_band, silence_s):
    """trustfly-operator's input count for the page's log (services/operator/core:
    HumanInputChannel + InputCounter): each Twist is clamped to the limits; it is an input when it
    differs from the held command beyond the dead band on some axis, and then becomes the held
    command; a silence longer than silence_s centres the held command without counting.
    Returns (count, the silences the log implies, those of them within 0.1 s of silence_s,
    which the operator may see either way). The end of the log is a silence (the page closed)."""
    def clamp(v, lo, hi):
        return min(max(v, lo), hi)

    def clean(e):
        return (clamp(e["linear_x"], limits["min_forward_mps"], limits["max_forward_mps"]),
                clamp(e["angular_z"], -limits["max_yaw_rate_radps"], limits["max_yaw_rate_radps"]),
                clamp(e["linear_z"], -limits["max_vertical_mps"], limits["max_vertical_mps"]))

    band = (dead_band["forward_mps"], dead_band["yaw_rate_radps"], dead_band["vertical_mps"])

    def exceeds(a, b):
        return any(abs(x - y) > d for x, y, d in zip(a, b, band))

    centred = (0.0, 0.0, 0.0)
    held, count, last_ms, ambiguous, silences = centred, 0, None, [], 0
    silence_ms = 1000.0 * silence_s
    for e in log:
        if e.get("gap"):
            held, last_ms = centred, None
            continue
        gaps = [e["max_gap_ms"]] + ([e["t_ms"] - last_ms] if last_ms is not None else [])
        ambiguous += [g for g in gaps if abs(g - silence_ms) < 100.0]
        if last_ms is not None and e["t_ms"] - last_ms > silence_ms:
            held, silences = centred, silences + 1
        c = clean(e)
        if exceeds(c, held):
            held, count = c, count + 1
        if e["max_gap_ms"] > silence_ms:   # centred inside this run: its next Twist counts again
            held, silences = centred, silences + 1
            if exceeds(c, held):
                held, count = c, count + 1
        last_ms = e["last_ms"]
    return count, silences + (1 if last_ms is not None else 0), ambiguous


def timeline(path):
    with open(path) as f:
        return [{"t": float(r["t_s"]), "x": float(r["x_m"]), "cmd_vx": float(r["cmd_vx_mps"]),
                 "inputs": int(r["input_count"])} for r in csv.DictReader(f)]


def centring(rows, t_release, silence_s, what):
    """The stick was forward before t_release and is centred (cmd_vx 0) from at most
    silence_s + MARGIN_S after it until 1.2 s after it (the driver's pause is 1.4 s). Returns
    the delay to the first 0."""
    before = [r["cmd_vx"] for r in rows if t_release - 1.0 <= r["t"] <= t_release - 0.1]
    check(before and max(before) > 0.5,
          f"{what}: no forward command in the second before (cmd_vx {before})")
    bound = silence_s + MARGIN_S
    after = [r for r in rows if t_release + bound <= r["t"] <= t_release + 1.2]
    check(after, f"{what}: the timeline ends before {t_release + bound:.2f} s")
    late = [(r["t"], r["cmd_vx"]) for r in after if r["cmd_vx"] != 0.0]
    check(not late, f"{what} at {t_release:.2f} s: cmd_vx still {late[:3]} after {bound:.1f} s")
    first = next(r["t"] for r in rows if r["t"] >= t_release and r["cmd_vx"] == 0.0)
    return first - t_release


def main():
    build, npm_dir = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    chromium = shutil.which("chromium")
    node = shutil.which("node")
    if chromium is None:
        return skip("no chromium (apt-get install chromium; orchestration/debian-packages.txt)")
    if node is None or not os.path.isdir(os.path.join(npm_dir, "node_modules", "puppeteer-core")):
        return skip("Node.js or puppeteer-core (pilot_station.npm_install) is missing")
    if not os.path.isfile(os.path.join(build, "services", "bridge", "station", "dist", "index.html")):
        return skip("the station is not bundled (target trustfly_station: needs npm and a registry)")
    limits, dead_band, silence_s = operator_rules()
    out = tempfile.mkdtemp(prefix="tf-pilot-station-")
    env = dict(os.environ, TRUSTFLY_BUILD_DIR=build)
    env.pop("ROS_DOMAIN_ID", None)
    t0 = time.monotonic()
    fly = subprocess.Popen([sys.executable, os.path.join(ROOT, "orchestration", "trustfly"), "fly",
                            "--no-build", "--forest", "sparse", "--pilot", "web", "--no-record",
                            "--timeout-s", str(TIMEOUT_S), "--bridge-port", str(BRIDGE_PORT),
                            "--out", out],
                           env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines, output = queue.Queue(), []

    def pump():
        for line in fly.stdout:
            output.append(line)
            lines.put(line)
    threading.Thread(target=pump, daemon=True).start()
    try:
        url = None
        deadline = time.monotonic() + 120
        while url is None and time.monotonic() < deadline and fly.poll() is None:
            try:
                m = re.search(r"pilot station: (http://127\.0\.0\.1:\d+/)", lines.get(timeout=0.5))
            except queue.Empty:
                continue
            url = m.group(1) if m else None
        check(url is not None, "no 'pilot station: http://...' line from fly:\n" + "".join(output)[-3000:])
        wait_for(lambda: ((read_json(os.path.join(out, "status", "sim.json")) or {})
                          .get("sim_time_s") or 0) > 0.5, 60, "the sim flying")
        t_ready = time.monotonic() - t0
        env_node = dict(os.environ, NODE_PATH=os.path.join(npm_dir, "node_modules"))
        drv = subprocess.run([node, os.path.join(HERE, "drive_station.cjs"), url, chromium],
                             env=env_node, capture_output=True, text=True, timeout=200)
        t_driven = time.monotonic() - t0
        try:
            rep = json.loads(drv.stdout.strip().splitlines()[-1])
        except (IndexError, ValueError):
            rep = None
        with open(os.path.join(out, "station_driver.json"), "w") as f:  # kept on failure
            f.write(drv.stdout + drv.stderr)
        check(drv.returncode == 0 and rep is not None and "error" not in rep,
              f"the browser driver failed ({drv.returncode}): "
              f"{(rep or {}).get('error') or drv.stdout[-2000:]}\n{drv.stderr[-2000:]}")

        # End the mission: the sim stops cleanly on SIGINT and writes its report.
        sim = ((read_json(os.path.join(out, "supervisor.json")) or {}).get("services") or {}).get("sim")
        check(sim and sim.get("pid"), "no sim pid in supervisor.json")
        os.kill(sim["pid"], signal.SIGINT)
        fly.wait(timeout=120)
        check(fly.returncode == 0, f"fly exited {fly.returncode}:\n{''.join(output)[-3000:]}")

        check(not rep["notes"], f"the page reported errors: {rep['notes']}")
        # The page: study flag, method, rendering.
        st = rep["study"]
        check(st["trust_hidden"] and st["method_hidden"] and not st["method_in_text"] and
              st["api_method"] is None, f"?study=1 shows something: {st}")
        check(rep["shown"]["method"] == "trust-aware" and not rep["shown"]["trust_hidden"],
              f"the plain page does not show the method and trust: {rep['shown']}")
        hover = rep["shots"]["hover"]
        check(hover["stddev"] > 5 and hover["colours"] >= 8, f"the 3-D view looks blank: {hover}")
        img = rep["image"]
        check(img["hover_vs_flying"] > 2.0 and img["flying_vs_later"] > 2.0,
              f"the rendered view does not change as the vehicle moves: {img}")
        check(rep["fps"] and min(rep["fps"]) > 0, f"no frame rate: {rep['fps']}")

        # Flown by the page.
        kb, gp = rep["phases"]["keyboard"], rep["phases"]["deadman"]
        kb_dx = kb["end"]["pose"]["x"] - kb["start"]["pose"]["x"]
        gp_dx = gp["end"]["pose"]["x"] - gp["start"]["pose"]["x"]
        check(kb_dx >= 10 and gp_dx >= 10, f"+x flown: keyboard {kb_dx:.1f} m, gamepad {gp_dx:.1f} m")
        rows = timeline(os.path.join(out, "timeline.csv"))
        in_tl = [r["x"] for r in rows if kb["start"]["sim"] <= r["t"] <= kb["end"]["sim"]]
        check(in_tl and max(in_tl) - in_tl[0] >= 9.5,
              f"timeline.csv: the keyboard phase flew {max(in_tl or [0]) - (in_tl or [0])[0]:.1f} m")

        # Inputs: the operator's count of what the page sent.
        with open(os.path.join(out, "metrics.json")) as f:
            metrics = json.load(f)
        log = rep["command_log"]
        from_log, silences, ambiguous = expected_inputs(log, limits, dead_band, silence_s)
        runs = [e for e in log if not e.get("gap")]
        check(not ambiguous, f"silences of {ambiguous} ms in the page's log are too close to the "
                             f"operator's {silence_s} s timeout to predict its count")
        operator = (read_json(os.path.join(out, "status", "operator.json")) or {}).get("counters") or {}
        stalls = operator.get("silence_timeouts", 0) - silences
        check(0 <= stalls <= 3, f"the operator saw {operator.get('silence_timeouts')} silences, the "
                                f"page's log {silences}")
        want = from_log + stalls
        check(metrics["num_inputs"] == want,
              f"metrics.json num_inputs {metrics['num_inputs']} != {want} from the page's "
              f"{len(runs)} distinct commands: {[(e['linear_x'], e['angular_z'], e['source']) for e in runs]}")
        check(rows[-1]["inputs"] == want, f"timeline input_count {rows[-1]['inputs']} != {want}")

        # Centring: deadman released, gamepad unplugged, page closed.
        delays = {what: centring(rows, rep["phases"][what]["released_sim_s"], silence_s, what)
                  for what in ("deadman", "unplug", "close")}
        bridge = (read_json(os.path.join(out, "status", "bridge.json")) or {}).get("counters") or {}
        fps = sorted(rep["fps"])
        print(f"pass: page at {url}; {len(fps)} fps samples, median {fps[len(fps) // 2]:.1f} "
              f"(min {fps[0]:.1f}, max {fps[-1]:.1f}); view hover/flying diff "
              f"{img['hover_vs_flying']}, hover/hover {img['hover_vs_hover']}; keyboard +{kb_dx:.1f} m, "
              f"gamepad +{gp_dx:.1f} m; {rep['commands_sent']} Twists sent "
              f"(bridge wrote {bridge.get('cmd_vel_written', '?')}), {len(runs)} distinct, "
              f"{want} inputs = metrics.json ({stalls} delivery stalls); stick centred after the deadman "
              f"{delays['deadman']:.2f} s, unplug {delays['unplug']:.2f} s, close "
              f"{delays['close']:.2f} s; services ready {t_ready:.0f} s, browser done "
              f"{t_driven:.0f} s, total {time.monotonic() - t0:.0f} s")
        return 0
    except Failed as e:
        print(f"FAIL: {e}")
        print(f"kept {out}")
        out = None
        return 1
    finally:
        stop(fly)
        if out:
            shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
