#!/usr/bin/python3
"""Container test: a batch flight of `trustfly experiment --cluster` flown by the worker image.

    worker_image_flight.py BUILD_DIR

GIVEN the Dask worker image built from BUILD_DIR by orchestration/containers/build_worker_image.sh
      (under a tag of this run's own), and the grid `experiment --operators 1 --forests sparse`
      (pilot 1 in the sparse forest with both methods: the smallest grid, 2 flights of the
      real trustfly-mission at full length) flown on the local pool as the reference;
WHEN  a Dask scheduler runs on an emulated host "sched" and ONE worker, a podman container of
      that image, joins it from a second host "w1" (`--network ns:/run/netns/...`), both
      network namespaces made by tests/integration/experiment/dask_hosts.py, and the driver on
      "sched" flies the same grid with `--cluster tcp://198.18.3.1:8786`;
THEN  the driver sees 1 worker with 1 thread and flies both flights without error, each
      flight's flight.json names the container's hostname as its host (the local pool's name
      this machine), and flights.csv equals the local pool's in every column but the planner's
      wall-clock timing.

The test's wrapper of test_experiment_hosts.py (a shell script that adds --goal-x) cannot go
into the image: build_worker_image.sh resolves the binary's libraries with ldd, and the image
has neither /bin/sh nor the wrapper's copy of the binary. The flights are the real binary's,
at the build machine's paths, as the image holds them (about 11 s each on a 2-core machine).

The container, the image tag, the scheduler and the namespaces are removed in every outcome
(SIGTERM included), and those of a killed earlier run (names carrying its dead pid) at the
start. Needs root, podman, runc, `ip netns` and python3-distributed; exits 77 (skipped)
without them. TRUSTFLY_CONTAINER_TEST_KEEP=DIR keeps the two output folders and the logs.
"""
import csv
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tests", "integration", "experiment"))

import dask_hosts  # noqa: E402

PY = "/usr/bin/python3"
TRUSTFLY = os.path.join(ROOT, "orchestration", "trustfly")
BUILD_IMAGE = os.path.join(ROOT, "orchestration", "containers", "build_worker_image.sh")
PREFIX = "wi"  # namespaces tfs<tag>-wi<pid>-<host>, container trustfly-wi<pid>-worker
IMAGE_REPO = "localhost/trustfly-worker-test"
SUBNET = "198.18.3.0/24"
TIMING_COLUMNS = {"planner_cycle_ms_p50", "planner_cycle_ms_p99"}
FLIGHTS = 2  # --operators 1: pilot 1 with both methods


def image_of(pid):
    return f"{IMAGE_REPO}:{PREFIX}{pid}"


def container_of(pid):
    return f"trustfly-{PREFIX}{pid}-worker"


def podman(*args, check=False, timeout=120):
    return subprocess.run(["podman", *args], capture_output=True, text=True, check=check,
                          timeout=timeout)


def skip_reason():
    if os.geteuid() != 0:
        return "needs root (rootful podman, ip netns)"
    for tool in ("podman", "runc", "ip"):
        if shutil.which(tool) is None:
            return f"{tool} missing (orchestration/trustfly setup installs it)"
    if subprocess.run(["dpkg-query", "-W", "-f=${Status}", "python3-distributed"],
                      capture_output=True, text=True).stdout != "install ok installed":
        return "python3-distributed is not installed (build_worker_image.sh copies it)"
    return dask_hosts.unavailable()


def pid_alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_leftovers():
    """Containers, image tags and namespaces of earlier runs whose process is gone."""
    removed = []
    names = podman("ps", "-a", "--format", "{{.Names}}").stdout.split()
    for name in names:
        m = re.fullmatch(rf"trustfly-{PREFIX}(\d+)-worker", name)
        if m and not pid_alive(int(m.group(1))):
            podman("rm", "-f", "-t", "0", name)
            removed.append(name)
    images = podman("images", "--format", "{{.Repository}}:{{.Tag}}").stdout.split()
    for image in images:
        m = re.fullmatch(rf"{re.escape(IMAGE_REPO)}:{PREFIX}(\d+)", image)
        if m and not pid_alive(int(m.group(1))):
            podman("rmi", "-f", image)
            removed.append(image)
    return removed + dask_hosts.remove_leftovers(PREFIX)


class SchedulerAndContainerHost(dask_hosts.DaskHosts):
    """The scheduler on host "sched" and a second host "w1" on which nothing is started: the
    worker container joins its network namespace."""

    def __init__(self, workdir, env):
        super().__init__(PREFIX, 1, workdir, env, subnet=SUBNET)
        self.roles = ["sched"]  # start() runs the scheduler only; w1 keeps its namespace

    def netns_path(self, role):
        return "/run/netns/" + self.network.hosts[self.names[role]]["netns"]


def experiment(out, *args):
    return [PY, TRUSTFLY, "experiment", "--no-build", "--forests", "sparse", "--operators", "1",
            "--out", out, *args]


def output_of(res):
    return res.stdout.replace("\r", "\n") + res.stderr


def summary(text):
    """(flown, cached, failed) from the driver's summary line."""
    for line in text.splitlines():
        if " flown, " in line and " from the cache, " in line:
            words = line.split(": ", 1)[1].replace(",", "").split()
            return int(words[0]), int(words[2]), int(words[6])
    return None


def flights_csv(out):
    with open(os.path.join(out, "flights.csv"), newline="") as f:
        return [{k: v for k, v in row.items() if k not in TIMING_COLUMNS}
                for row in csv.DictReader(f)]


def flight_hosts(out):
    """{flight folder: host of flight.json}."""
    d = os.path.join(out, "flights")
    hosts = {}
    for name in sorted(os.listdir(d)):
        try:
            with open(os.path.join(d, name, "flight.json")) as f:
                hosts[name] = json.load(f).get("host")
        except (OSError, ValueError):
            hosts[name] = None
    return hosts


class Failure(Exception):
    pass


def run(build_dir, work, t0):
    pid = os.getpid()
    image, container = image_of(pid), container_of(pid)
    worker_host = f"{PREFIX}{pid}-container"  # the container's hostname
    elapsed = lambda: f"{time.monotonic() - t0:.0f} s"
    env = dict(os.environ, TRUSTFLY_BUILD_DIR=build_dir, MPLBACKEND="Agg",
               PYTHONDONTWRITEBYTECODE="1", MPLCONFIGDIR=os.path.join(work, "mplconfig"),
               TMPDIR=os.path.join(work, "tmp"))
    os.makedirs(env["TMPDIR"])
    pool_out, cluster_out = os.path.join(work, "pool"), os.path.join(work, "cluster")
    hosts = None
    try:
        # ---- the image --------------------------------------------------------------------
        res = subprocess.run([BUILD_IMAGE, build_dir, "--tag", image], capture_output=True,
                             text=True, timeout=300)
        if res.returncode != 0:
            raise Failure(f"build_worker_image.sh exited {res.returncode}:\n"
                          f"{res.stdout}{res.stderr}")
        print(f"{res.stdout.strip()} ({elapsed()})", flush=True)

        # ---- the reference: the local pool ------------------------------------------------
        res = subprocess.run(experiment(pool_out, "--jobs", "2"), env=env, capture_output=True,
                             text=True, timeout=300)
        text = output_of(res)
        if res.returncode != 0 or summary(text) != (FLIGHTS, 0, 0):
            raise Failure(f"local pool run (exit {res.returncode}):\n{text}")
        print(f"local pool flew {FLIGHTS} flights ({elapsed()})", flush=True)

        # ---- scheduler on "sched", the worker container on "w1" ---------------------------
        hosts = SchedulerAndContainerHost(os.path.join(work, "hosts"), env)
        hosts.start()
        res = podman("run", "-d", "--pull=never", "--name", container, "--hostname", worker_host,
                     "--network", f"ns:{hosts.netns_path('w1')}", image, hosts.address,
                     "--nthreads", "1", "--host", hosts.addresses["w1"], "--no-dashboard",
                     "--name", "container-worker", "--death-timeout", "60")
        if res.returncode != 0:
            raise Failure(f"podman run exited {res.returncode}: {res.stderr.strip()}")
        deadline = time.monotonic() + 90
        while hosts.registered() < 1:
            state = podman("inspect", "-f", "{{.State.Running}}", container).stdout.strip()
            if state != "true":
                raise Failure("the worker container exited before it registered")
            if time.monotonic() > deadline:
                raise Failure("the worker container did not register within 90 s")
            time.sleep(0.2)
        print(f"scheduler {hosts.address}, worker container on {hosts.addresses['w1']} "
              f"registered ({elapsed()})", flush=True)

        # ---- the same grid on the cluster, driver on the scheduler's host -----------------
        res = subprocess.run(hosts.wrap("sched", experiment(cluster_out, "--cluster",
                                                            hosts.address)),
                             env=env, capture_output=True, text=True, timeout=300)
        text = output_of(res)
        if res.returncode != 0:
            raise Failure(f"cluster run exited {res.returncode}:\n{text}")
        print(f"cluster run done ({elapsed()})", flush=True)

        # ---- checks -----------------------------------------------------------------------
        problems = []
        if f"Dask scheduler {hosts.address}: 1 worker(s), 1 thread(s)" not in text:
            problems.append("the driver did not see exactly the container's worker")
        if summary(text) != (FLIGHTS, 0, 0):
            problems.append(f"cluster summary {summary(text)}, expected ({FLIGHTS}, 0, 0)")
        cluster_hosts, pool_hosts = flight_hosts(cluster_out), flight_hosts(pool_out)
        if len(cluster_hosts) != FLIGHTS or set(cluster_hosts.values()) != {worker_host}:
            problems.append(f"cluster flights' hosts {cluster_hosts}, expected {worker_host}")
        if set(pool_hosts.values()) != {socket.gethostname()}:
            problems.append(f"local pool flights' hosts {pool_hosts}")
        pool_rows, cluster_rows = flights_csv(pool_out), flights_csv(cluster_out)
        if len(pool_rows) != FLIGHTS or "error" in pool_rows[0] or "error" in cluster_rows[0]:
            problems.append(f"flights.csv rows: pool {pool_rows}, cluster {cluster_rows}")
        elif pool_rows != cluster_rows:
            diff = [(k, p.get(k), c.get(k)) for p, c in zip(pool_rows, cluster_rows)
                    for k in p if p.get(k) != c.get(k)]
            problems.append(f"flights.csv differs (column, pool, cluster): {diff}")
        if problems:
            raise Failure("; ".join(problems) + "\n" + text)
        return (f"{FLIGHTS} flights flown by the worker container (host {worker_host}), "
                f"flights.csv equal to the local pool's but {sorted(TIMING_COLUMNS)}")
    finally:
        logs = ""
        if podman("container", "exists", container).returncode == 0:
            res = podman("logs", container)
            logs = res.stdout + res.stderr
        keep = os.environ.get("TRUSTFLY_CONTAINER_TEST_KEEP")
        if keep:
            os.makedirs(keep, exist_ok=True)
            with open(os.path.join(keep, "worker-container.log"), "w") as f:
                f.write(logs)
        if sys.exc_info()[0] is not None:
            print("--- worker container (last lines)\n" +
                  "\n".join(logs.rstrip().splitlines()[-15:]), flush=True)
            if hosts is not None:
                print(hosts.log_tail("sched"), flush=True)
        podman("rm", "-f", "-t", "0", container)
        if hosts is not None:
            hosts.stop()
        podman("rmi", "-f", image)
        if keep:
            for name in ("pool", "cluster", "hosts"):
                if os.path.isdir(os.path.join(work, name)):
                    shutil.copytree(os.path.join(work, name), os.path.join(keep, name),
                                    dirs_exist_ok=True)


def main():
    if len(sys.argv) != 2:
        print("usage: worker_image_flight.py BUILD_DIR", file=sys.stderr)
        return 2
    build_dir = os.path.abspath(sys.argv[1])
    reason = skip_reason()
    if reason:
        print(f"SKIP: {reason}")
        return 77
    os.environ.setdefault("CONTAINERS_CONF",
                          os.path.join(ROOT, "orchestration", "containers", "containers.conf"))
    # SIGTERM (ctest's timeout) unwinds like an error: container, image and hosts go.
    signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum))
    removed = remove_leftovers()
    if removed:
        print(f"removed what a killed earlier run left: {', '.join(removed)}")
    t0 = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="trustfly-worker-image-test.") as work:
        try:
            verdict = run(build_dir, work, t0)
        except (Failure, subprocess.TimeoutExpired) as e:
            print(f"FAIL: {e}")
            return 1
    print(f"PASS: {verdict}; wall time {time.monotonic() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
