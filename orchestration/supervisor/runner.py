"""The supervisor proper: start in order, wait for readiness, restart with back-off, stop.

One thread, one poll loop (children are polled, never waited on in a blocking way), so a signal
is handled within one poll period. Everything the outside world can see is in the run dir (see
the package docstring): supervisor.pid, supervisor.json (rewritten atomically on every change
and at least once a second), logs/<service>.log and status/<service>.json.
"""
import json
import os
import shutil
import signal
import subprocess
import threading
import time

from . import domains, netemu
from .launch import LaunchError

EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_USAGE = 2
EXIT_NETWORK = 3
EXIT_TIMEOUT = 4
EXIT_BUSY = 5
EXIT_SERVICE_FAILED = 10     # + the service's index
EXIT_SERVICE_NOT_READY = 40  # + the service's index
EXIT_SIGNAL = 128            # + the signal number (130 SIGINT, 143 SIGTERM)

POLL_S = 0.05


def write_json_atomically(path, obj):
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(obj, f, indent=1)
        f.write("\n")
    os.replace(tmp, path)


def read_json(path):
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def pid_alive(pid):
    """True if pid runs and looks like a supervisor (python running trustfly / the package)."""
    try:
        os.kill(pid, 0)
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            cmd = f.read().decode(errors="replace")
    except (OSError, ValueError):
        return False
    return "trustfly" in cmd or "supervisor" in cmd


def describe_exit(code):
    if code is None:
        return "running"
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    meaning = {0: "clean stop", 1: "runtime failure", 2: "bad flags or config"}.get(code, "")
    return f"exit {code}" + (f" ({meaning})" if meaning else "")


class ServiceRun:
    """One service of the launch file across all its incarnations."""

    def __init__(self, svc, run_dir):
        self.svc = svc
        self.state = "waiting"          # waiting|starting|ready|restarting|failed|stopped
        self.proc = None
        self.logf = None
        self.restarts = 0
        self.exit_codes = []
        self.started_at = None          # wall clock of the current incarnation
        self.start_mono = None
        self.ready_deadline = None
        self.restart_at = None
        self.log_offset = 0
        self.log_path = os.path.join(run_dir, "logs", f"{svc.name}.log")
        self.status_path = os.path.join(run_dir, "status", f"{svc.name}.json")
        self.waiting_for = ""           # why it is not ready yet (for messages)
        self.argv = []

    @property
    def pid(self):
        return self.proc.pid if self.proc is not None else None

    def alive(self):
        return self.proc is not None and self.proc.poll() is None

    def to_json(self, host_name):
        return {"pid": self.pid if self.alive() else None, "state": self.state,
                "restarts": self.restarts, "restart_budget": self.svc.restart.budget,
                "exit_codes": self.exit_codes, "host": host_name, "started_at": self.started_at,
                "mission_end": self.svc.mission_end, "log": self.log_path,
                "status_file": self.status_path if self.svc.status_file else None,
                "waiting_for": self.waiting_for if self.state == "starting" else "",
                "command": self.argv}


class Supervisor:
    def __init__(self, launch, run_dir, root, domain_id=None, qos_file=None, log=None,
                 extra_env=None, domain_lease=None, kind="up"):
        self.launch = launch
        self.run_dir = os.path.abspath(run_dir)
        self.root = root
        # The domain: a lease taken by the caller (fly, experiment), else --domain, the launch
        # file's domain_id, ROS_DOMAIN_ID, 0; run() then takes its lock (domains.py).
        self.domain_lease = domain_lease
        self.own_lease = False
        self.kind = kind
        if domain_lease is not None:
            self.domain_id, self.domain_source = domain_lease.domain, domain_lease.source
        elif domain_id is not None:
            self.domain_id, self.domain_source = domain_id, "--domain"
        elif launch.domain_id is not None:
            self.domain_id, self.domain_source = launch.domain_id, "launch file"
        elif os.environ.get("ROS_DOMAIN_ID"):
            self.domain_id, self.domain_source = int(os.environ["ROS_DOMAIN_ID"]), "ROS_DOMAIN_ID"
        else:
            self.domain_id, self.domain_source = 0, "default"
        self.qos_file = qos_file or os.path.join(root, "orchestration", "qos", "profiles.xml")
        self.say = log or (lambda msg: print(f"[supervisor] {msg}", flush=True))
        self.extra_env = dict(extra_env or {})
        self.runs = [ServiceRun(s, self.run_dir) for s in launch.services]
        self.network = (netemu.EmulatedNetwork(launch.network, self.run_dir, self.qos_file)
                        if launch.network.hosts else netemu.LoopbackNetwork(self.qos_file))
        self.state = "starting"
        self.exit_code = None
        self.reason = ""
        self.signal_received = None
        self.started_at = time.time()
        self.t0 = time.monotonic()
        self.last_write = 0.0
        self.pid_path = os.path.join(self.run_dir, "supervisor.pid")
        self.json_path = os.path.join(self.run_dir, "supervisor.json")

    # -- bookkeeping -----------------------------------------------------------------------------
    def write_state(self, force=True):
        now = time.monotonic()
        if not force and now - self.last_write < 1.0:
            return
        self.last_write = now
        doc = {"launch": {"name": self.launch.name, "file": self.launch.path,
                          "params": self.launch.params},
               "state": self.state, "pid": os.getpid(), "started_at": self.started_at,
               "domain_id": self.domain_id, "exit_code": self.exit_code, "reason": self.reason,
               "domain_source": self.domain_source,
               "domain_lock": self.domain_lease.path if self.domain_lease else None,
               "network": self.network.describe(),
               "services": {r.svc.name: r.to_json(r.svc.host or "local") for r in self.runs}}
        write_json_atomically(self.json_path, doc)

    def set_state(self, run, state):
        if run.state != state:
            run.state = state
            self.write_state()

    def claim_run_dir(self):
        os.makedirs(os.path.join(self.run_dir, "logs"), exist_ok=True)
        os.makedirs(os.path.join(self.run_dir, "status"), exist_ok=True)
        try:
            with open(self.pid_path, encoding="utf-8") as f:
                other = int(f.read().strip() or 0)
        except (OSError, ValueError):
            other = 0
        if other and other != os.getpid() and pid_alive(other):
            return other
        with open(self.pid_path, "w", encoding="utf-8") as f:
            f.write(f"{os.getpid()}\n")
        return 0

    def take_domain(self):
        """Holds the domain's lock for the whole run (domains.py): the caller's lease (its
        record now names this process and run dir), else a lease of our own. None, or the
        exit code when the domain is held by another running mission (EXIT_USAGE)."""
        if self.domain_lease is not None:
            self.domain_lease.update(pid=os.getpid(), run_dir=self.run_dir)
            return None
        info = domains.mission_info(self.kind, domains.mission_description(self.launch.params)
                                    or f"launch file {self.launch.path}", self.run_dir,
                                    self.launch.params, launch=self.launch.name)
        try:
            self.domain_lease = domains.acquire(self.domain_id, info, self.domain_source)
        except domains.DomainBusy as e:
            free = domains.free_domain(exclude=(self.domain_id,))
            hint = (f"`up --domain {free}` ({free} is free now)" if free is not None else
                    "`up --domain M` with a domain no mission holds")
            self.reason = e.summary()
            self.say(f"error: {e.message(hint)}")
            return EXIT_USAGE
        except (OSError, ValueError) as e:
            self.reason = f"cannot take the lock of DDS domain {self.domain_id}: {e}"
            self.say(f"error: {self.reason}")
            return EXIT_INTERNAL
        self.own_lease = True
        self.say(f"DDS domain {self.domain_id} ({self.domain_source}; join with "
                 f"ROS_DOMAIN_ID={self.domain_id}; lock {self.domain_lease.path})")
        return None

    # -- signals ---------------------------------------------------------------------------------
    def on_signal(self, signum, frame):
        if self.signal_received is not None and self.state == "stopping":
            self.kill_now = True          # a second signal: do not wait for the grace period
        self.signal_received = self.signal_received or signum

    # -- services --------------------------------------------------------------------------------
    def preflight(self):
        """Every executable must exist before anything starts (a typo is not a crash loop)."""
        for r in self.runs:
            exe = r.svc.executable
            found = os.path.isfile(exe) if "/" in exe else bool(shutil.which(exe))
            if not found or ("/" in exe and not os.access(exe, os.X_OK)):
                raise LaunchError(f"{self.launch.path}: services[{r.svc.index}] ({r.svc.name})."
                                  f"executable: '{exe}' is not an executable file"
                                  + ("" if found else " (not built? see `trustfly build`)"))

    def service_env(self, svc):
        env = dict(os.environ)
        env.update(self.extra_env)
        env = self.network.env(svc.host, env)
        env["ROS_DOMAIN_ID"] = str(self.domain_id)
        env.update(svc.env)
        return env

    def start(self, run):
        svc = run.svc
        argv = svc.argv()
        if svc.status_file:
            argv += ["--status-file", run.status_path,
                     "--status-period-s", f"{self.launch.status_period_s:g}"]
        try:
            os.unlink(run.status_path)     # a ready from the previous incarnation must not count
        except FileNotFoundError:
            pass
        run.argv = argv
        wrapped = self.network.wrap(svc.host, argv) if svc.host else argv
        if run.logf is not None:
            run.logf.close()
        run.logf = open(run.log_path, "a", encoding="utf-8")
        run.log_offset = run.logf.tell()
        incarnation = len(run.exit_codes) + 1
        run.logf.write(f"==== supervisor: {svc.name} start {incarnation} "
                       f"{time.strftime('%Y-%m-%dT%H:%M:%S')}"
                       f"{' on host ' + svc.host if svc.host else ''}: {' '.join(argv)}\n")
        run.logf.flush()
        run.log_offset = run.logf.tell()
        try:
            run.proc = subprocess.Popen(
                wrapped, env=self.service_env(svc), cwd=self.run_dir,
                stdin=None if svc.interactive else subprocess.DEVNULL,
                stdout=None if svc.interactive else run.logf,
                stderr=run.logf if svc.interactive else subprocess.STDOUT,
                start_new_session=not svc.interactive)
        except OSError as e:
            run.proc = None
            return f"cannot start {argv[0]}: {e.strerror}"
        run.started_at = time.time()
        run.start_mono = time.monotonic()
        run.ready_deadline = run.start_mono + svc.ready.timeout_s
        run.waiting_for = "start"
        self.set_state(run, "starting")
        self.write_state()
        return None

    def check_ready(self, run):
        svc = run.svc
        if svc.ready.log:
            try:
                with open(run.log_path, encoding="utf-8", errors="replace") as f:
                    f.seek(run.log_offset)
                    if svc.ready.log not in f.read():
                        run.waiting_for = f"'{svc.ready.log}' in its log"
                        return False
            except OSError:
                return False
        if svc.status_file:
            st = read_json(run.status_path)
            if st is None:
                run.waiting_for = "its status file"
                return False
            if st.get("state") != "ready":
                run.waiting_for = f"state ready (status file says {st.get('state')})"
                return False
            matched = st.get("matched") or {}
            missing = []
            for ep, n in svc.ready.matched.items():
                have = matched.get(ep)
                if have is None:
                    missing.append(f"{ep} (no such endpoint; it has: {', '.join(matched)})")
                elif have < n:
                    missing.append(f"{ep} ({have} of {n} matched)")
            if missing:
                run.waiting_for = "; ".join(missing)
                return False
        run.waiting_for = ""
        return True

    def signal_run(self, run, sig):
        if not run.alive():
            return
        try:
            if run.svc.interactive:
                run.proc.send_signal(sig)
            else:
                os.killpg(run.proc.pid, sig)
        except (ProcessLookupError, PermissionError):
            pass

    def handle_exit(self, run):
        """A child exited on its own. Returns an exit code for the supervisor if the run is over."""
        code = run.proc.returncode
        run.exit_codes.append(code)
        svc = run.svc
        how = describe_exit(code)
        if code == 0 and svc.mission_end:
            self.say(f"{svc.name} ended the mission ({how})")
            self.set_state(run, "stopped")
            return EXIT_OK
        if code == 0:
            self.say(f"{svc.name} stopped by itself ({how}); not restarted")
            self.set_state(run, "stopped")
            return None
        if code > 0 and code in svc.restart.no_restart_exit_codes:
            self.say(f"{svc.name} {how}: not restarted (exit {code} is in its "
                     f"no_restart_exit_codes); its log:\n{tail(run.log_path)}")
            return self.fail_service(run, f"{svc.name}: {how}, not restarted",
                                     EXIT_SERVICE_FAILED)
        if run.restarts >= svc.restart.budget:
            self.say(f"{svc.name} {how}; restart budget ({svc.restart.budget}) spent; its log:\n"
                     f"{tail(run.log_path)}")
            return self.fail_service(
                run, f"{svc.name}: {how}, restart budget {svc.restart.budget} spent",
                EXIT_SERVICE_FAILED)
        delay = svc.restart.delay_s(run.restarts + 1)
        self.say(f"{svc.name} {how}; restart {run.restarts + 1} of {svc.restart.budget} "
                 f"in {delay:.2f} s")
        run.restart_at = time.monotonic() + delay
        self.set_state(run, "restarting")
        return None

    def fail_service(self, run, reason, base_code):
        """Marks the service failed for good. A critical one ends the run (base_code + its
        index); for a non-critical one the mission goes on (None)."""
        self.set_state(run, "failed")
        if not run.svc.critical:
            self.say(f"{reason}; not mission-critical: the mission goes on without it")
            return None
        self.reason = reason
        return base_code + run.svc.index

    def poll_children(self):
        """Handles exits and due restarts of every started service; returns an exit code when
        the run is over, else None."""
        for run in self.runs:
            if run.proc is not None and run.state in ("starting", "ready") and not run.alive():
                rc = self.handle_exit(run)
                if rc is not None:
                    return rc
            if run.state == "restarting" and time.monotonic() >= run.restart_at:
                run.restarts += 1
                rc = self.start_or_fail(run)
                if rc is not None:
                    return rc
                self.say(f"{run.svc.name} restarted (pid {run.pid}, restart {run.restarts})")
            if run.state == "starting" and run.alive() and self.check_ready(run):
                self.set_state(run, "ready")
                if run.restarts:
                    self.say(f"{run.svc.name} ready again (pid {run.pid})")
        return None

    def check_outside(self):
        """Signals and the launch file's timeout; returns an exit code or None."""
        if self.signal_received is not None:
            name = signal.Signals(self.signal_received).name
            self.say(f"{name}: stopping every service")
            self.reason = f"stopped by {name}"
            return EXIT_SIGNAL + self.signal_received
        if self.launch.timeout_s is not None and time.monotonic() - self.t0 > self.launch.timeout_s:
            self.reason = f"timeout: the run took longer than timeout_s={self.launch.timeout_s:g} s"
            self.say(self.reason)
            return EXIT_TIMEOUT
        return None

    def start_or_fail(self, run):
        """Starts (or restarts) one service; on failure marks it failed and returns the exit code."""
        err = self.start(run)
        if not err:
            return None
        self.say(f"{run.svc.name}: {err}")
        return self.fail_service(run, f"{run.svc.name}: {err}", EXIT_SERVICE_FAILED)

    def start_in_order(self):
        for run in self.runs:
            rc = self.start_or_fail(run)
            if rc is not None:
                return rc
            while run.state not in ("ready", "failed"):
                rc = self.poll_children()
                rc = self.check_outside() if rc is None else rc
                if rc is not None:
                    return rc
                if run.state == "starting" and time.monotonic() > run.ready_deadline:
                    reason = (f"{run.svc.name} not ready after {run.svc.ready.timeout_s:g} s;"
                              f" waiting for {run.waiting_for}")
                    self.say(f"{reason}; its log:\n{tail(run.log_path)}")
                    if not run.svc.critical:
                        self.signal_run(run, signal.SIGKILL)
                    rc = self.fail_service(run, reason, EXIT_SERVICE_NOT_READY)
                    if rc is not None:
                        return rc
                    break
                if run.state == "stopped":   # exited 0 before it was ready
                    reason = f"{run.svc.name} exited before it was ready"
                    self.say(f"{reason}; its log:\n{tail(run.log_path)}")
                    rc = self.fail_service(run, reason, EXIT_SERVICE_NOT_READY)
                    if rc is not None:
                        return rc
                    break
                self.write_state(force=False)
                time.sleep(POLL_S)
            if run.state == "failed":
                continue
            host = f" on {run.svc.host}" if run.svc.host else ""
            self.say(f"{run.svc.name} ready{host} (pid {run.pid}, "
                     f"{time.monotonic() - run.start_mono:.1f} s)")
        return None

    def supervise(self):
        while True:
            rc = self.poll_children()
            rc = self.check_outside() if rc is None else rc
            if rc is not None:
                return rc
            self.write_state(force=False)
            time.sleep(POLL_S * 2)

    def stop_all(self):
        """SIGINT to every running service (last started first), SIGKILL after grace_s."""
        self.kill_now = False
        alive = [r for r in reversed(self.runs) if r.alive()]
        for r in alive:
            self.signal_run(r, signal.SIGINT)
        deadline = time.monotonic() + self.launch.grace_s
        while any(r.alive() for r in alive) and time.monotonic() < deadline and not self.kill_now:
            time.sleep(POLL_S)
        for r in alive:
            if r.alive():
                self.say(f"{r.svc.name} did not stop within {self.launch.grace_s:g} s of SIGINT;"
                         " SIGKILL")
                self.signal_run(r, signal.SIGKILL)
                try:
                    r.proc.wait(timeout=5)
                except subprocess.TimeoutExpired:
                    pass
        for r in self.runs:
            if r.proc is not None and r in alive:
                r.exit_codes.append(r.proc.returncode)
            if r.state in ("starting", "ready", "restarting", "waiting"):
                r.state = "stopped"
            if r.logf is not None:
                r.logf.close()
                r.logf = None

    # -- the whole run ---------------------------------------------------------------------------
    def run(self):
        """Runs the launch file to its end; returns the exit code (package docstring)."""
        self.kill_now = False
        other = self.claim_run_dir()
        if other:
            self.say(f"another supervisor (pid {other}) runs in {self.run_dir}; "
                     f"`trustfly down --run-dir {self.run_dir}` first")
            return EXIT_BUSY
        rc = self.take_domain()
        if rc is not None:
            try:
                os.unlink(self.pid_path)
            except OSError:
                pass
            return rc
        handlers = {}
        if threading.current_thread() is threading.main_thread():
            handlers = {s: signal.signal(s, self.on_signal)
                        for s in (signal.SIGINT, signal.SIGTERM)}
        rc = EXIT_INTERNAL
        try:
            self.write_state()
            try:
                self.preflight()
            except LaunchError as e:
                self.reason = str(e)
                self.say(f"error: {e}")
                rc = EXIT_USAGE
                return rc
            try:
                self.network.setup()
            except netemu.NetworkError as e:
                self.reason = f"network: {e}"
                self.say(f"error: cannot make the emulated hosts: {e}")
                rc = EXIT_NETWORK
                return rc
            if self.network.kind == "emulated":
                d = self.network.describe()
                self.say("hosts: " + ", ".join(f"{n} {h['address']} (netns {h['netns']})"
                                                for n, h in d["hosts"].items())
                         + f"; discovery {d['discovery']}")
            self.write_state()
            rc = self.start_in_order()
            if rc is None:
                self.state = "running"
                self.write_state()
                self.say(f"all {len(self.runs)} services ready (domain {self.domain_id})")
                rc = self.supervise()
            return rc
        except Exception as e:     # a bug here must still stop the services
            self.reason = f"internal error: {type(e).__name__}: {e}"
            self.say(self.reason)
            rc = EXIT_INTERNAL
            raise
        finally:
            self.state = "stopping"
            self.write_state()
            self.stop_all()
            self.network.teardown()
            self.exit_code = rc
            self.state = ("completed" if rc == EXIT_OK else
                          "stopped" if rc >= EXIT_SIGNAL else "failed")
            self.write_state()
            for s, h in handlers.items():
                signal.signal(s, h)
            try:
                os.unlink(self.pid_path)
            except OSError:
                pass
            if self.own_lease:      # every service has stopped: the domain is free again
                self.domain_lease.release()


def tail(path, n=15):
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            lines = f.readlines()[-n:]
    except OSError:
        return "  (no log)"
    return "".join("  | " + l for l in lines).rstrip("\n")
