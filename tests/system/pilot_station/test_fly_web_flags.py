#!/usr/bin/env python3
"""`orchestration/trustfly fly --pilot web`'s flags, without flying: a speed other than real time
and --no-bridge are refused with exit 2 and a message naming the flag; the station.json that the
bridge serves carries the method, and with --hide-method does not.
    test_fly_web_flags.py
Exit 0 pass, 1 fail."""
import json
import os
import subprocess
import sys
import tempfile
from importlib.machinery import SourceFileLoader

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(HERE)))
TRUSTFLY = os.path.join(ROOT, "orchestration", "trustfly")
sys.dont_write_bytecode = True  # nothing written into the source tree
sys.path.insert(0, os.path.join(ROOT, "tests", "tools"))
from script_checks import Failed, check  # noqa: E402


def fly(*flags):
    with tempfile.TemporaryDirectory() as out:
        r = subprocess.run([sys.executable, TRUSTFLY, "fly", "--no-build", "--pilot", "web",
                            "--out", out, *flags], capture_output=True, text=True, timeout=60)
    return r.returncode, r.stdout + r.stderr


def main():
    try:
        for flags, named in ((["--speed", "lockstep"], "--speed lockstep"),
                             (["--speed", "2"], "--speed 2"),
                             (["--no-bridge"], "--no-bridge"),
                             (["--secure"], "--bridge-allow-publish")):
            rc, text = fly(*flags)
            check(rc == 2 and named in text and "--pilot web" in text,
                  f"fly --pilot web {' '.join(flags)}: exit {rc}, {text.strip()!r}")
        tf = SourceFileLoader("trustfly_cli", TRUSTFLY).load_module()
        with tempfile.TemporaryDirectory() as out:
            with open(tf.write_station_json(out, "sparse", "trust-unaware", False)) as f:
                shown = json.load(f)
            with open(tf.write_station_json(out, "sparse", "trust-unaware", True)) as f:
                text = f.read()
        check(shown["method"] == "trust-unaware" and shown["camera"]["horizontal_fov_deg"] == 90.0
              and shown["camera"]["offset_m"] == [0.1, 0.0, 0.0], f"station.json: {shown}")
        hidden = json.loads(text)
        check("method" not in hidden and "trust-unaware" not in text and hidden["hide_method"],
              f"--hide-method station.json: {text}")
        print("pass: --speed lockstep / 2, --no-bridge and --secure alone refused with exit 2; "
              "station.json with and without the method")
        return 0
    except Failed as e:
        print(f"FAIL: {e}")
        return 1


if __name__ == "__main__":
    sys.exit(main())
