"""Helpers of the script-style system tests (exit 0 pass, 1 fail): a failure exception, a check,
a tolerant JSON read, a bounded wait and stopping a child. Standard library only."""
import json
import signal
import subprocess
import time


class Failed(Exception):
    pass


def check(cond, msg):
    if not cond:
        raise Failed(msg)


def read_json(path):
    """The JSON document at path, or None while it is missing or partly written."""
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def wait_for(fn, timeout_s, what):
    """fn()'s first truthy value, polled every 0.1 s; Failed after timeout_s."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        v = fn()
        if v:
            return v
        time.sleep(0.1)
    raise Failed(f"timed out after {timeout_s:.0f} s waiting for {what}")


def stop(proc, grace_s=30):
    """Ends a child still running (e.g. a `fly` a failed check left behind): SIGINT, and
    SIGKILL when it has not exited within grace_s."""
    if proc.poll() is not None:
        return
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout=grace_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
