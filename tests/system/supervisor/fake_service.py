#!/usr/bin/env python3
"""A stand-in service for the supervisor's fast tests (no DDS): it writes the status file of
common/include/trustfly/common/service.hpp and behaves as --mode says.

  ready        ready, runs until SIGINT/SIGTERM (exit 0)
  crash        ready, then exits 1 after --after-s
  config       exits 2 at once (a config error)
  end          ready, then exits 0 after --after-s (a mission's end)
  unmatched    ready, but its endpoint "sub rt/x" never matches
  deaf         ready, ignores SIGINT (the supervisor must SIGKILL it)
  crash-once   exits 1 after --after-s the first time (marker file --marker), then like ready
"""
import argparse
import json
import os
import signal
import sys
import time

p = argparse.ArgumentParser()
p.add_argument("--mode", required=True)
p.add_argument("--after-s", type=float, default=0.3)
p.add_argument("--marker", default="")
p.add_argument("--status-file", default="")
p.add_argument("--status-period-s", type=float, default=0.5)
p.add_argument("--config", default="")
a = p.parse_args()

stop = False


def on_signal(signum, frame):
    global stop
    stop = True


signal.signal(signal.SIGTERM, on_signal)
signal.signal(signal.SIGINT, signal.SIG_IGN if a.mode == "deaf" else on_signal)
t0 = time.monotonic()


def status(state):
    if not a.status_file:
        return
    doc = {"service": "fake", "pid": os.getpid(), "state": state,
           "uptime_s": time.monotonic() - t0, "sim_time_s": 1.5,
           "matched": {"sub rt/x": 0 if a.mode == "unmatched" else 1},
           "counters": {"cycles": int((time.monotonic() - t0) * 10), "inputs_rejected": 2,
                        "dropped": 0}, "detail": ""}
    tmp = a.status_file + ".tmp"
    with open(tmp, "w") as f:
        json.dump(doc, f)
    os.replace(tmp, a.status_file)


if a.mode == "config":
    print("fake: bad config key 'x'", file=sys.stderr)
    sys.exit(2)
mode = a.mode
if mode == "crash-once":
    if os.path.exists(a.marker):
        mode = "ready"
    else:
        open(a.marker, "w").close()
        mode = "crash"
print("fake: ready", flush=True)
while not stop:
    status("ready")
    if mode in ("crash", "end") and time.monotonic() - t0 > a.after_s:
        status("failed" if mode == "crash" else "stopped")
        sys.exit(1 if mode == "crash" else 0)
    time.sleep(min(0.05, a.status_period_s))
status("stopped")
print("fake: stopped", flush=True)
sys.exit(0)
