#!/usr/bin/python3
"""Batch flights per minute on the local pool and on Dask, and what Dask costs per flight.

    bench_experiment.py [--flights N] [--goal-x M] [--rounds R] [--json PATH] [--keep DIR]
    orchestration/trustfly bench experiment [--json PATH]

The same N short sparse flights (default 8: pilots 1..N/2, both methods, goal line x = 15 m)
fly through the experiment's runner (orchestration/flights/runner.py: BatchRun.fly, as
`trustfly experiment` does) in four set-ups, each with an empty cache, so every flight flies:

    pool      the local thread pool, 2 flights at a time (`experiment --jobs 2`)
    local:2   a LocalCluster of 2 single-threaded worker processes on 127.0.0.1
              (`experiment --cluster local:2`)
    hosts:1   `dask scheduler` and 1 `dask worker --nthreads 1`, each on a host of its own
    hosts:2   the same with 2 workers (network namespaces made by
              tests/integration/experiment/dask_hosts.py; root only, else left out)

The load of a shared machine drifts, so every set-up runs in each of R rounds (default 2),
the order reversed every other round, and the rounds add up. Each run is a process of its own
(on the scheduler's host for hosts:N) with a cache of its own. Every task is timed where it
runs (start and end of the flight task, wall clock; the hosts share this machine's clock) and
in the driver (submit, result). Per flight:

    flight     task end - task start (the mission process and the task's own file work)
    overhead   dispatch + return: task start - max(submit, end of the previous task on the
               same worker), plus result in the driver - task end

`overhead %` = mean overhead / mean flight (experiment_sched_overhead_pct: local:2's). The
wall-clock estimate beside it: (wall of local:2 - wall of the pool) / flights / mean flight of
the pool. Flights per minute = flights / wall of the flying (first submit to last result). The
start (hashing the build, starting or reaching the cluster) is the `start s` column, not in
it. The workers of hosts:N share this machine's cores (`cores`).

Prints a Markdown table and, with --json, writes {"benchmark": "experiment", "metrics": {...},
"rows": [...]} as the other benchmarks do (bench/include/trustfly/bench/report.hpp). Exit 1 when
a flight fails; no speed is asserted.
"""
import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.path.abspath(os.environ.get("TRUSTFLY_BUILD_DIR", os.path.join(ROOT, "build")))
PY = "/usr/bin/python3"
sys.path.insert(0, os.path.join(ROOT, "orchestration"))
sys.path.insert(0, os.path.join(ROOT, "tests", "integration", "experiment"))

from flights import task as flight_task  # noqa: E402

HOSTS_PREFIX = "db"  # namespace names tfs<tag>-db<pid>-<host>
HOSTS_SUBNET = "198.18.3.0/24"


def log(msg):
    print(f"[bench experiment] {msg}", file=sys.stderr, flush=True)


# ---- one set-up, in a process of its own (--measure) ------------------------------------------
def timed_fly(spec):
    """flight_task.fly(spec) (DaskPool's task), timed. Functions of __main__ travel to Dask
    workers by value (cloudpickle), and with them flight_task, which the runner registers by
    value: a worker needs no copy of orchestration/."""
    return timed_call(flight_task.fly, spec)


def timed_fly_retrying(spec, retries, running):
    """flight_task.fly_retrying (LocalPool's task), timed."""
    return timed_call(flight_task.fly_retrying, spec, retries, running)


def timed_call(fn, *args):
    """fn(*args) (a flight task) with the wall-clock start and end and the worker it ran on."""
    t_start = time.time()
    res = fn(*args)
    t_end = time.time()
    worker = threading.current_thread().name
    if "distributed" in sys.modules:
        try:
            worker = sys.modules["distributed"].get_worker().address
        except ValueError:  # not in a Dask worker
            pass
    return dict(res, t_start=t_start, t_end=t_end, worker=worker)


class TimedPool:
    """A runner pool (LocalPool or DaskPool) whose tasks are timed_call()s; keeps the driver's
    submit and result time of each."""

    def __init__(self, pool, runner):
        self.pool = pool
        self.runner = runner
        self.description = pool.description
        self.stamps = []  # [submit, result, future]

    def submit(self, spec):
        # What LocalPool.submit and DaskPool.submit run, timed.
        stamp = [time.time(), None, None]
        if isinstance(self.pool, self.runner.LocalPool):
            fut = self.pool.executor.submit(timed_fly_retrying, spec, self.pool.retries,
                                            self.pool.running)
        else:
            fut = self.pool.executor.submit(timed_fly, spec)
        stamp[2] = fut
        self.stamps.append(stamp)
        fut.add_done_callback(lambda f, s=stamp: s.__setitem__(1, time.time()))
        return fut

    def stop(self):
        self.pool.stop()

    def tasks(self):
        """[{submit, result, t_start, t_end, worker}] of the tasks that returned."""
        out = []
        for submit, result, fut in self.stamps:
            try:
                res = fut.result()
            except Exception:  # noqa: BLE001 - a failed flight is reported by the runner
                continue
            out.append(dict(submit=submit, result=result, t_start=res["t_start"],
                            t_end=res["t_end"], worker=res["worker"]))
        return out


def per_task(tasks):
    """[(flight s, overhead s)] per task: see the module's docstring."""
    rows = []
    last_end = {}
    for t in sorted(tasks, key=lambda t: t["t_start"]):
        ready = max(t["submit"], last_end.get(t["worker"], t["submit"]))
        dispatch = max(0.0, t["t_start"] - ready)
        back = max(0.0, t["result"] - t["t_end"])
        last_end[t["worker"]] = t["t_end"]
        rows.append((t["t_end"] - t["t_start"], dispatch + back))
    return rows


def flight_list(n, goal_x, flights_dir):
    """n sparse flights: pilots 1..ceil(n/2), both methods, seed = pilot (the experiment's grid)."""
    flights = []
    for i in range(n):
        pilot, method = i // 2 + 1, ("trust-aware", "trust-unaware")[i % 2]
        name = f"sparse_{method}_p{pilot}_s{pilot}"
        identity = {"forest": "sparse", "method": method, "pilot": str(pilot),
                    "seed": str(pilot), "pilot_style": "gap", "pilot_trust_coupling": "1",
                    "goal_x_m": str(goal_x)}
        args = ["--forest", "sparse", "--method", method, "--pilot", str(pilot), "--seed",
                str(pilot), "--pilot-style", "gap", "--pilot-trust-coupling", "1",
                "--goal-x", str(goal_x)]
        flights.append((name, name, identity, args, os.path.join(flights_dir, name)))
    return flights


def measure(args):
    """One set-up (args.measure: pool | local:N | tcp://HOST:PORT); prints RESULT {json}."""
    from flights import runner
    out = os.path.abspath(args.out)
    run = runner.BatchRun(args.binary, ROOT, os.path.join(out, "cache"), 0, log)
    try:
        run.prepare()
    except runner.SetupError as e:
        log(f"error: {e}")
        return 2
    flights = flight_list(args.flights, args.goal_x, os.path.join(out, "flights"))
    t0 = time.monotonic()
    if args.measure == "pool":
        pool_cm = runner.local_pool(2, 0)
    else:
        pool_cm = runner.dask_cluster(runner.parse_cluster(args.measure), run, 0, log)
    try:
        return fly_timed(args, runner, run, pool_cm, flights, t0)
    except runner.SetupError as e:
        log(f"error: {e}")
        return 2


def fly_timed(args, runner, run, pool_cm, flights, t0):
    """The flights on the pool pool_cm makes, timed; prints RESULT. t0: the set-up's start."""
    with pool_cm as pool:
        timed = TimedPool(pool, runner)
        t_fly = time.monotonic()
        outcome = run.fly(flights, timed, lambda outcome, total: None)
        wall = time.monotonic() - t_fly
        tasks = timed.tasks()
        workers = len({t["worker"] for t in tasks})
    stopped = time.monotonic()
    result = {"mode": args.measure, "flights": len(flights), "flown": outcome.flown,
              "cached": outcome.cached, "errors": outcome.errors, "wall_s": wall,
              "start_s": t_fly - t0, "stop_s": stopped - t_fly - wall,
              "workers_used": workers, "per_task": per_task(tasks),
              "description": pool.description}
    print("RESULT " + json.dumps(result), flush=True)
    return 0 if not outcome.errors and outcome.flown == len(flights) else 1


# ---- the benchmark ---------------------------------------------
def run_measure(cmd_prefix, mode, label, binary, tmp, args, env):
    """The set-up `mode` (--measure's value) measured in a process of its own (cmd_prefix:
    on which host), its flights and cache in tmp/label. Returns its RESULT."""
    out = os.path.join(tmp, label.replace(":", ""))
    cmd = cmd_prefix + [PY, os.path.abspath(__file__), "--measure", mode, "--binary", binary,
                        "--out", out, "--flights", str(args.flights), "--goal-x",
                        str(args.goal_x)]
    log(f"{label}: {args.flights} flights")
    res = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, text=True, timeout=900)
    lines = [l for l in res.stdout.splitlines() if l.startswith("RESULT ")]
    if not lines:
        raise RuntimeError(f"{label}: the measurement printed no result (exit {res.returncode})")
    return dict(json.loads(lines[-1][len("RESULT "):]), mode=label)


def merge(label, rounds):
    """One set-up's rounds as one: flights, wall and tasks added up."""
    return {"mode": label, "flights": sum(r["flights"] for r in rounds),
            "flown": sum(r["flown"] for r in rounds),
            "errors": {f"{r['mode']}/{k}": v for r in rounds for k, v in r["errors"].items()},
            "wall_s": sum(r["wall_s"] for r in rounds),
            "start_s": statistics.fmean(r["start_s"] for r in rounds),
            "per_task": [t for r in rounds for t in r["per_task"]]}


def summarise(r):
    flight = [f for f, _ in r["per_task"]]
    over = [o for _, o in r["per_task"]]
    r["mean_flight_s"] = statistics.fmean(flight) if flight else float("nan")
    r["mean_overhead_s"] = statistics.fmean(over) if over else float("nan")
    r["overhead_pct"] = 100.0 * r["mean_overhead_s"] / r["mean_flight_s"] if flight else float(
        "nan")
    r["flights_per_min"] = 60.0 * r["flown"] / r["wall_s"] if r["wall_s"] > 0 else float("nan")
    return r


def fmt(v, precision=1):
    return "nan" if v != v else f"{v:.{precision}f}"


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--flights", type=int, default=8, help="flights per set-up (default 8)")
    p.add_argument("--goal-x", type=float, default=15.0, help="goal line, m (default 15)")
    p.add_argument("--rounds", type=int, default=2,
                   help="runs of every set-up, alternating their order (default 2)")
    p.add_argument("--json", help="write the benchmark's JSON here")
    p.add_argument("--keep", metavar="DIR", help="work in DIR and keep it (logs, flights)")
    p.add_argument("--measure", help=argparse.SUPPRESS)
    p.add_argument("--binary", help=argparse.SUPPRESS)
    p.add_argument("--out", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.measure:
        return measure(args)
    if args.flights < 1 or args.rounds < 1:
        p.error("--flights and --rounds must be at least 1")
    mission = os.path.join(BUILD, "services", "mission", "trustfly-mission")
    if not os.access(mission, os.X_OK):
        log(f"error: {mission} is not built (orchestration/trustfly build)")
        return 2
    import dask_hosts  # tests/integration/experiment: the hosts of the integration test
    load_start = os.getloadavg()[0]
    tmp = os.path.abspath(args.keep) if args.keep else tempfile.mkdtemp(
        prefix="trustfly_bench_experiment_")
    os.makedirs(tmp, exist_ok=True)
    runs = {}
    try:
        # A copy: a rebuild during the benchmark cannot change the flights.
        binary = os.path.join(tmp, "trustfly-mission")
        shutil.copy2(mission, binary)
        os.makedirs(os.path.join(tmp, "worker-tmp"), exist_ok=True)
        env = dict(os.environ, TMPDIR=os.path.join(tmp, "worker-tmp"),
                   PYTHONDONTWRITEBYTECODE="1")
        reason = dask_hosts.unavailable()
        if reason is None:
            removed = dask_hosts.remove_leftovers(HOSTS_PREFIX)
            if removed:
                log(f"removed what a killed earlier run left: {', '.join(removed)}")
            labels = ["pool", "local:2", "hosts:1", "hosts:2"]
        else:
            log(f"workers on hosts left out: {reason}")
            labels = ["pool", "local:2"]
        runs = {label: [] for label in labels}
        # The machine's load drifts: each round runs every set-up, in the reverse order of the
        # round before.
        for k in range(1, args.rounds + 1):
            for label in (labels if k % 2 else labels[::-1]):
                name = f"{label}-r{k}"
                if label.startswith("hosts:"):
                    n = int(label.split(":")[1])
                    with dask_hosts.DaskHosts(HOSTS_PREFIX, n, os.path.join(tmp, name), env,
                                              subnet=HOSTS_SUBNET) as hosts:
                        r = run_measure(hosts.wrap("sched", []), hosts.address, name, binary,
                                        tmp, args, env)
                else:
                    r = run_measure([], label, name, binary, tmp, args, env)
                runs[label].append(r)
    except RuntimeError as e:
        log(f"error: {e}")
        return 2
    finally:
        if not args.keep:
            shutil.rmtree(tmp, ignore_errors=True)
    results = [summarise(merge(label, rs)) for label, rs in runs.items()]
    load_end = os.getloadavg()[0]
    failed = {r["mode"]: r["errors"] for r in results if r["errors"] or r["flown"] != r["flights"]}
    pool, local2 = results[0], results[1]
    cores = os.cpu_count() or 0
    wall_pct = (100.0 * (local2["wall_s"] - pool["wall_s"]) / pool["flights"] /
                pool["mean_flight_s"])
    metrics = {"experiment_flights_per_min_pool": pool["flights_per_min"],
               "experiment_flights_per_min_local2": local2["flights_per_min"],
               "experiment_sched_overhead_pct": local2["overhead_pct"],
               "experiment_sched_overhead_ms_local2": 1000.0 * local2["mean_overhead_s"],
               "experiment_sched_overhead_pct_pool": pool["overhead_pct"],
               "experiment_wall_overhead_pct_local2": wall_pct,
               "experiment_mean_flight_s_pool": pool["mean_flight_s"],
               "flights": float(args.flights), "rounds": float(args.rounds),
               "goal_x_m": args.goal_x, "cores": float(cores),
               "load_avg_1min_start": load_start, "load_avg_1min_end": load_end}
    for r in results[2:]:
        n = r["mode"].split(":")[1]
        metrics[f"experiment_flights_per_min_hosts{n}"] = r["flights_per_min"]
        metrics[f"experiment_sched_overhead_pct_hosts{n}"] = r["overhead_pct"]
    rows = []
    for r in results:
        workers = {"pool": "2 threads", "local:2": "2 processes"}.get(r["mode"])
        workers = workers or f"{r['mode'].split(':')[1]} on hosts"
        rows.append({"mode": r["mode"], "workers": workers, "flights": str(r["flown"]),
                     "wall s": fmt(r["wall_s"]), "flights/min": fmt(r["flights_per_min"]),
                     "mean flight s": fmt(r["mean_flight_s"], 2),
                     "overhead ms/flight": fmt(1000.0 * r["mean_overhead_s"], 0),
                     "overhead %": fmt(r["overhead_pct"], 2), "start s": fmt(r["start_s"])})
    columns = list(rows[0])
    print("\n### benchmark: experiment\n")
    print(f"{args.flights} sparse flights to x = {args.goal_x:g} m per set-up and round, "
          f"{args.rounds} round(s), empty caches, {cores} cores (the hosts' workers share "
          f"them), load average {load_start:.1f} at the start, {load_end:.1f} at the end\n")
    print("| " + " | ".join(columns) + " |")
    print("|" + "---|" * len(columns))
    for row in rows:
        print("| " + " | ".join(row[c] for c in columns) + " |")
    print("\n| headline | value |\n|---|---|")
    for k in sorted(metrics):
        print(f"| {k} | {metrics[k]:.6g} |")
    sys.stdout.flush()
    if args.json:
        clean = {k: (v if v == v else None) for k, v in metrics.items()}
        with open(args.json, "w") as f:
            json.dump({"benchmark": "experiment", "metrics": clean, "rows": rows}, f, indent=2)
            f.write("\n")
    if failed:
        log(f"error: flights failed: {failed}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
