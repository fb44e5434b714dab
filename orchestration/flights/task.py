"""One batch flight as a task: what a worker runs (a thread of the local pool or a Dask worker).

Standard library only, and shipped to Dask workers by value (cloudpickle), so a worker needs
python3-distributed, the mission binary and the config root, not this source tree.

fly(spec) runs `BINARY --root ROOT --out TMP <flight flags>` in a temporary folder of the
worker and returns what the flight wrote (every file of TMP, metrics.json among them) and its
output. The driver stores and places the files (orchestration/flights/cache.py). A spec with
`root_files` ({relative path: bytes}: an effective configuration of `trustfly sweep`) flies
with those files as its root, written into the temporary folder, so the worker needs no copy.
"""
import hashlib
import os
import socket
import subprocess
import tempfile
import threading
import time

# sha256 of files by (path, size, mtime_ns): a worker hashes the binary once, not per flight.
_digests = {}
# Largest file a flight may return (timeline.csv of a 300 s flight is under 2 MB).
MAX_FILE_BYTES = 64 * 1024 * 1024
LOG_TAIL_LINES = 15


class FlightCrashed(RuntimeError):
    """The mission process died of a signal (killed, out of memory): worth a retry."""


class WorkerMismatch(RuntimeError):
    """This worker's binary or config files are not the driver's: its results would be filed
    under the wrong cache key, so it flies nothing."""


class Stopped(RuntimeError):
    """The driver is stopping: the flight was not flown."""


def sha256_file(path):
    """Hex sha256 of a file's bytes (cached by path, size and mtime). Raises OSError."""
    st = os.stat(path)
    key = (os.path.abspath(path), st.st_size, st.st_mtime_ns)
    digest = _digests.get(key)
    if digest is None:
        h = hashlib.sha256()
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
        digest = h.hexdigest()
        _digests[key] = digest
    return digest


def check_build(spec):
    """None when this worker's binary and config files hash as spec says, else the reason.
    Config files that travel with the spec (root_files) are checked in place of the worker's."""
    host = socket.gethostname()
    binary = spec["binary"]
    if not os.access(binary, os.X_OK):
        return f"worker {host}: {binary} is not an executable file"
    try:
        if sha256_file(binary) != spec["binary_sha256"]:
            return (f"worker {host}: {binary} is not the driver's build "
                    f"(sha256 differs from {spec['binary_sha256'][:12]})")
        root_files = spec.get("root_files")
        for rel, digest in spec["configs"].items():
            if root_files is not None:
                data = root_files.get(rel)
                if data is None or hashlib.sha256(data).hexdigest() != digest:
                    return f"worker {host}: the task's copy of {rel} does not match its digest"
                continue
            path = os.path.join(spec["root"], rel)
            if sha256_file(path) != digest:
                return f"worker {host}: {path} differs from the driver's"
    except OSError as e:
        return f"worker {host}: {e}"
    return None


class Running:
    """The flights a local pool is running, so the driver can stop them when interrupted.
    (Dask tasks get none: a module global holding a lock would not travel with the task.)"""

    def __init__(self):
        self.lock = threading.Lock()
        self.procs = set()
        self.stopping = threading.Event()

    def stop(self):
        """Kill the running flights and start no more."""
        self.stopping.set()
        with self.lock:
            procs = list(self.procs)
        for p in procs:
            try:
                p.kill()
            except OSError:
                pass


def _tail(text, lines=LOG_TAIL_LINES):
    return "\n".join(text.rstrip().splitlines()[-lines:])


def fly(spec, running=None):
    """Fly one flight. spec: binary, binary_sha256, root, configs ({relative path: sha256}),
    args (the flight's flags), name (for messages).

    Returns {"ok": True, "files": {name: bytes}, "log": text, "host", "wall_s"} or, when the
    binary exits non-zero or writes no metrics.json, {"ok": False, "error": text, "log",
    "host", "wall_s"} (deterministic: not worth a retry). Raises WorkerMismatch or
    FlightCrashed (killed by a signal), which the executor retries. running: a Running that
    tracks the process (local pool)."""
    if running is not None and running.stopping.is_set():
        raise Stopped(spec["name"])
    problem = check_build(spec)
    if problem:
        raise WorkerMismatch(problem)
    host = socket.gethostname()
    t0 = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="trustfly-flight-") as tmp:
        out = os.path.join(tmp, "out")
        root = spec["root"]
        if spec.get("root_files") is not None:
            root = os.path.join(tmp, "root")
            for rel, data in spec["root_files"].items():
                path = os.path.join(root, rel)
                os.makedirs(os.path.dirname(path), exist_ok=True)
                with open(path, "wb") as f:
                    f.write(data)
        cmd = [spec["binary"], "--root", root, "--out", out] + list(spec["args"])
        with open(os.path.join(tmp, "mission.log"), "w+b") as logf:
            proc = subprocess.Popen(cmd, stdout=logf, stderr=subprocess.STDOUT,
                                    stdin=subprocess.DEVNULL)
            if running is not None:
                with running.lock:
                    running.procs.add(proc)
            try:
                rc = proc.wait()
            finally:
                if running is not None:
                    with running.lock:
                        running.procs.discard(proc)
            logf.seek(0)
            log = logf.read().decode("utf-8", "replace")
        wall_s = time.monotonic() - t0
        base = {"host": host, "log": log, "wall_s": wall_s}
        if rc < 0:
            raise FlightCrashed(f"{spec['name']} on {host}: trustfly-mission killed by signal "
                                f"{-rc}; its output:\n{_tail(log)}")
        if rc != 0:
            last = " / ".join(l.strip() for l in _tail(log, 3).splitlines() if l.strip())
            return dict(base, ok=False, error=f"trustfly-mission exit code {rc} on {host}: "
                                               f"{last or '(no output)'}")
        files = {}
        if os.path.isdir(out):
            for name in sorted(os.listdir(out)):
                path = os.path.join(out, name)
                if not os.path.isfile(path):
                    continue
                if os.path.getsize(path) > MAX_FILE_BYTES:
                    return dict(base, ok=False,
                                error=f"{name} is larger than {MAX_FILE_BYTES} bytes on {host}")
                with open(path, "rb") as f:
                    files[name] = f.read()
        if "metrics.json" not in files:
            return dict(base, ok=False,
                        error=f"trustfly-mission exited 0 on {host} but wrote no metrics.json")
        return dict(base, ok=True, files=files)


def fly_retrying(spec, retries, running=None):
    """fly() with up to `retries` more attempts after WorkerMismatch or FlightCrashed: what
    Dask's retries= does for the local pool."""
    for attempt in range(retries + 1):
        try:
            return fly(spec, running)
        except (FlightCrashed, WorkerMismatch):
            if attempt == retries:
                raise

