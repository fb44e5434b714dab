"""The experiment's batch flights: through the cache, on a local thread pool or a Dask cluster.

    run = BatchRun(binary, root, cache_dir, retries, log)
    run.prepare()                         # digests of the binary and config files (SetupError)
    with local_pool(jobs) / dask_cluster(spec, run) as pool:
        outcome = run.fly(flights, pool)  # {flight: metrics}, {flight: error}, counts

A flight may fly on a config root of its own (ConfigRoot: the effective configuration
`trustfly-mission --check-config --write-config` wrote); its files' digests then key the cache
and their bytes travel with the task.

Each flight is looked up in the cache (orchestration/flights/cache.py) first; the missing ones
are flown, one task each (orchestration/flights/task.py), and every result is filed in the cache
as it arrives, so an interrupted run loses only the flights in the air. A flight that fails for
good (the binary exits non-zero, or every attempt crashed or lost its worker) is returned with
its error and not cached.

Dask stays on loopback unless an address is given: `local:N` starts N single-threaded worker
processes on 127.0.0.1, every listening socket (scheduler, workers, nannies, dashboards)
bound to 127.0.0.1.
"""
import concurrent.futures
import contextlib
import hashlib
import json
import os
import re
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from flights import cache as flight_cache  # noqa: E402
from flights import task as flight_task  # noqa: E402


class SetupError(RuntimeError):
    """The grid cannot start (no binary, bad config, no cluster); the message says why."""


def parse_cluster(text):
    """`local:N` -> ("local", N); `tcp://HOST:PORT` -> ("tcp", text). Raises ValueError."""
    m = re.fullmatch(r"local:(\d+)", text)
    if m:
        n = int(m.group(1))
        if not 1 <= n <= 256:
            raise ValueError(f"--cluster {text}: the number of workers must be in 1..256")
        return "local", n
    m = re.fullmatch(r"tcp://([A-Za-z0-9.\-]+|\[[0-9A-Fa-f:]+\]):(\d+)", text)
    if m and 1 <= int(m.group(2)) <= 65535:
        return "tcp", text
    raise ValueError(f"--cluster '{text}' is not local:N or tcp://HOST:PORT "
                     "(a Dask scheduler, docs/cluster.md)")


def import_distributed():
    """The `distributed` module, or SetupError naming the package and the interpreter."""
    try:
        import distributed
    except ImportError as e:
        raise SetupError(f"--cluster needs Dask (Debian: python3-distributed python3-dask, "
                         f"which `orchestration/trustfly setup` installs); {sys.executable} "
                         f"cannot import it: {e}") from None
    return distributed


class ConfigRoot:
    """An effective config root: the files trustfly-mission reads, as written under `path`.
    files: the relative paths (--check-config's list)."""

    def __init__(self, path, files):
        self.path = os.path.abspath(path)
        self.files = {}
        for rel in files:
            full = os.path.join(self.path, rel)
            try:
                with open(full, "rb") as f:
                    self.files[rel] = f.read()
            except OSError as e:
                raise SetupError(f"config file {full}: {e.strerror}") from None
        self.configs = {rel: hashlib.sha256(data).hexdigest() for rel, data in self.files.items()}


class Outcome:
    def __init__(self):
        self.results = {}  # flight -> metrics dict
        self.errors = {}   # flight -> error text
        self.cached = 0
        self.flown = 0


class BatchRun:
    def __init__(self, binary, root, cache_dir, retries, log):
        self.binary = os.path.abspath(binary)
        self.root = os.path.abspath(root)
        self.cache = None
        self.cache_dir = cache_dir
        self.retries = retries
        self.log = log
        self.binary_sha256 = None
        self.configs = None  # {path relative to root: sha256}

    def prepare(self):
        """Hash the binary and the config files it reads; open the cache. Raises SetupError."""
        if not os.access(self.binary, os.X_OK):
            raise SetupError(f"{self.binary} is not built (run `orchestration/trustfly build`, "
                             "or leave out --no-build)")
        self.binary_sha256 = flight_task.sha256_file(self.binary)
        files = self.config_files()
        self.configs = {}
        for rel in files:
            path = os.path.join(self.root, rel)
            try:
                self.configs[rel] = flight_task.sha256_file(path)
            except OSError as e:
                raise SetupError(f"config file {path}: {e.strerror}") from None
        self.cache = flight_cache.FlightCache(self.cache_dir)

    def config_files(self):
        """The config files the binary reads, relative to root: its own list when it has
        `--check-config` (which also validates them), else cache.MISSION_CONFIG_FILES."""
        try:
            usage = subprocess.run([self.binary, "--help"], capture_output=True, text=True,
                                   timeout=30)
            has_check = "--check-config" in usage.stdout + usage.stderr
        except (OSError, subprocess.TimeoutExpired):
            has_check = False
        if not has_check:
            self.log("note: trustfly-mission has no --check-config; the cache key covers "
                     "orchestration/flights/cache.py MISSION_CONFIG_FILES")
            return list(flight_cache.MISSION_CONFIG_FILES)
        res = subprocess.run([self.binary, "--root", self.root, "--check-config"],
                             capture_output=True, text=True, timeout=60)
        if res.returncode != 0:
            raise SetupError("the configuration does not load (trustfly-mission --check-config, "
                             f"exit {res.returncode}): {(res.stderr or res.stdout).strip()}")
        files = []
        for line in res.stdout.splitlines():
            path = line.strip()
            if not path:
                continue
            absolute = os.path.abspath(os.path.join(self.root, path))
            if not absolute.startswith(self.root + os.sep):
                raise SetupError(f"trustfly-mission --check-config lists {path}, outside "
                                 f"--root {self.root}")
            files.append(os.path.relpath(absolute, self.root))
        if not files:
            raise SetupError("trustfly-mission --check-config listed no config files")
        return files

    def spec(self, name, args, config_root=None):
        spec = {"binary": self.binary, "binary_sha256": self.binary_sha256, "root": self.root,
                "configs": self.configs, "args": list(args), "name": name}
        if config_root is not None:
            spec.update(root=config_root.path, configs=config_root.configs,
                        root_files=config_root.files)
        return spec

    def build_spec(self):
        return self.spec("(build check)", [])

    def fly(self, flights, pool, progress):
        """flights: [(flight, name, identity {flag: text}, args, dest folder[, ConfigRoot])]
        (without a ConfigRoot: the run's root). Cached flights are placed at once, the others
        flown on pool (a Pool below). progress(outcome, total) is called after each result. Returns an Outcome; KeyboardInterrupt propagates after
        the pool has stopped (what arrived is in the cache)."""
        outcome = Outcome()
        todo = []
        for flight, name, identity, args, dest, *rest in flights:
            config_root = rest[0] if rest else None
            configs = config_root.configs if config_root is not None else self.configs
            key = flight_cache.flight_key(self.binary_sha256, configs, identity)
            metrics = self.cache.load(key)
            if metrics is not None:
                self.cache.place(key, dest)
                outcome.results[flight] = metrics
                outcome.cached += 1
            else:
                todo.append((flight, name, identity, args, dest, key, config_root))
        progress(outcome, len(flights))
        futures = {}
        try:
            for flight, name, identity, args, dest, key, config_root in todo:
                futures[pool.submit(self.spec(name, args, config_root))] = (
                    flight, name, identity, dest, key, config_root)
            for fut in concurrent.futures.as_completed(futures):
                flight, name, identity, dest, key, config_root = futures[fut]
                self._collect(fut, flight, name, identity, dest, key, outcome, config_root)
                progress(outcome, len(flights))
        except BaseException:
            pool.stop()
            raise
        return outcome

    def _collect(self, fut, flight, name, identity, dest, key, outcome, config_root=None):
        try:
            res = fut.result()
        except Exception as e:  # crashed or lost its worker on every attempt
            text = str(e).strip() or type(e).__name__
            outcome.errors[flight] = f"{type(e).__name__}: {text.splitlines()[0]}"
            self._write_log(dest, text)
            return
        if not res["ok"]:
            outcome.errors[flight] = res["error"]
            self._write_log(dest, res["log"])
            return
        info = {"identity": identity, "binary": self.binary, "binary_sha256": self.binary_sha256,
                "configs": self.configs, "host": res["host"], "wall_s": round(res["wall_s"], 3),
                "flown_at": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
        if config_root is not None:
            info.update(configs=config_root.configs, config_root=config_root.path)
        try:
            metrics = json.loads(res["files"]["metrics.json"])
        except ValueError as e:
            outcome.errors[flight] = f"metrics.json from {res['host']} is not JSON: {e}"
            return
        try:
            self.cache.store(key, res["files"], res["log"], info)
            self.cache.place(key, dest)
        except OSError as e:
            outcome.errors[flight] = f"flew on {res['host']}, but its results cannot be stored: {e}"
            return
        outcome.results[flight] = metrics
        outcome.flown += 1

    @staticmethod
    def _write_log(dest, text):
        os.makedirs(dest, exist_ok=True)
        for stale in ("metrics.json", "timeline.csv", "forest.csv", "flight.json"):
            with contextlib.suppress(FileNotFoundError):
                os.unlink(os.path.join(dest, stale))  # not this flight's any more
        with open(os.path.join(dest, "mission.log"), "w", encoding="utf-8") as f:
            f.write(text)


class LocalPool:
    """Flights as threads of this process, each running the binary (the default, --jobs N)."""

    def __init__(self, jobs, retries):
        self.jobs = jobs
        self.retries = retries
        self.executor = concurrent.futures.ThreadPoolExecutor(max_workers=jobs)
        self.running = flight_task.Running()
        self.description = f"local pool of {jobs} flight(s) at a time"

    def submit(self, spec):
        return self.executor.submit(flight_task.fly_retrying, spec, self.retries, self.running)

    def stop(self):
        self.running.stop()
        self.executor.shutdown(wait=True, cancel_futures=True)

    def close(self):
        self.executor.shutdown(wait=True)


@contextlib.contextmanager
def local_pool(jobs, retries):
    pool = LocalPool(jobs, retries)
    try:
        yield pool
    finally:
        pool.close()


class DaskPool:
    """Flights as Dask tasks (one task per flight, retries= for crashes and lost workers)."""

    def __init__(self, client, retries, description):
        self.client = client
        self.executor = client.get_executor(retries=retries, pure=False)
        self.description = description

    def submit(self, spec):
        return self.executor.submit(flight_task.fly, spec)

    def stop(self):
        self.executor.shutdown(wait=False)


@contextlib.contextmanager
def dask_cluster(cluster, run, retries, log, connect_timeout_s=20):
    """A DaskPool on `cluster` (parse_cluster's result): a LocalCluster on 127.0.0.1 for
    ("local", N), else the scheduler at the address. Every worker must have the driver's
    binary and config files (same sha256 at the same paths), else SetupError."""
    distributed = import_distributed()
    import cloudpickle
    # The task module travels with the task: workers need not have this source tree.
    cloudpickle.register_pickle_by_value(flight_task)
    kind, value = cluster
    local = None
    client = None
    try:
        if kind == "local":
            local = distributed.LocalCluster(n_workers=value, threads_per_worker=1,
                                             processes=True, host="127.0.0.1",
                                             # the HTTP servers (dashboards, health) too
                                             dashboard_address="127.0.0.1:0",
                                             worker_dashboard_address="127.0.0.1:0")
            client = distributed.Client(local)
            description = (f"LocalCluster of {value} worker process(es) on 127.0.0.1 "
                           f"({local.scheduler_address})")
        else:
            try:
                client = distributed.Client(value, timeout=connect_timeout_s)
            except (OSError, TimeoutError) as e:
                raise SetupError(f"--cluster {value}: no Dask scheduler answers ({e}); start one "
                                 "with `dask scheduler --host HOST` (docs/cluster.md)") from None
            try:
                client.wait_for_workers(1, timeout=connect_timeout_s)
            except (OSError, TimeoutError):
                raise SetupError(f"--cluster {value}: the scheduler has no workers after "
                                 f"{connect_timeout_s:.0f} s; start them with `dask worker "
                                 f"{value} --nthreads 1`") from None
            description = f"Dask scheduler {value}"
        problems = client.run(flight_task.check_build, run.build_spec())
        bad = {worker: why for worker, why in problems.items() if why}
        if bad:
            raise SetupError("these workers do not have the driver's build: " +
                             "; ".join(f"{w}: {why}" for w, why in sorted(bad.items())))
        workers = client.scheduler_info().get("workers", {})
        threads = sum(w.get("nthreads", 1) for w in workers.values())
        log(f"{description}: {len(workers)} worker(s), {threads} thread(s)")
        pool = DaskPool(client, retries, description)
        yield pool
    finally:
        if client is not None:
            client.close()
        if local is not None:
            local.close()
