"""A Dask scheduler and its workers, each on an emulated host of its own, on this machine.

    remove_leftovers("dt")                            # what a killed run with this prefix left
    with DaskHosts("dt", workers=2, workdir=tmp, env=env) as hosts:
        hosts.address                                 # tcp://198.18.2.1:8786
        subprocess.run(hosts.wrap("sched", argv))     # a driver on the scheduler's host

The hosts are network namespaces made by orchestration/supervisor/netemu.py (EmulatedNetwork:
per host a namespace with `lo` and `eth0`, one end of a veth pair whose other end is a port of
a bridge without an address, and a /dev/shm of its own). The addresses are test-only ones
(198.18.0.0/15, RFC 2544) with no default route, so nothing the hosts send leaves them, and
this machine's own namespace cannot reach them either: whatever talks to the scheduler (the
experiment's driver) runs on one of the hosts, through wrap().

The scheduler runs `dask scheduler` on the host "sched" (the subnet's first address, port
8786), each worker `dask worker --nthreads 1` on "w1", "w2", ... (the next addresses), as
Debian's python3-distributed installs them (/usr/bin/dask, else `/usr/bin/python3 -m
distributed.cli.dask_*`). Namespace names carry the prefix and the owner's pid
(`tfs<tag>-<prefix><pid>-<host>`), so remove_leftovers() removes those of a dead owner only.

Needs root and `ip netns` (unavailable() says why not).
"""
import ipaddress
import os
import re
import signal
import subprocess
import sys
import time
import types

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(
    __file__)))))
sys.path.insert(0, os.path.join(ROOT, "orchestration"))

from supervisor import netemu  # noqa: E402

PY = "/usr/bin/python3"
SCHEDULER_PORT = 8786


def unavailable():
    """None when namespaces and Dask's command-line tools can be used here, else the reason."""
    reason = netemu.netns_available()
    if reason:
        return reason
    if subprocess.run([PY, "-c", "import distributed"], capture_output=True).returncode != 0:
        return f"{PY} cannot import distributed (Debian: python3-distributed)"
    return None


def dask_command(kind):
    """argv of `dask scheduler` or `dask worker` (kind)."""
    if os.access("/usr/bin/dask", os.X_OK):
        return ["/usr/bin/dask", kind]
    return [PY, "-m", f"distributed.cli.dask_{kind}"]


def _pid_alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_leftovers(prefix):
    """Removes the namespaces (their processes, veth pairs, /dev/shm folders, bridge) of runs
    with this prefix whose owner process is gone. Returns the namespaces removed."""
    listing = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout
    pattern = re.compile(rf"^tfs([0-9a-f]{{4}})-{re.escape(prefix)}(\d+)-([A-Za-z0-9]+)$")
    by_tag = {}
    for line in listing.splitlines():
        name = line.split()[0] if line.split() else ""
        m = pattern.match(name)
        if m and not _pid_alive(int(m.group(2))):
            by_tag.setdefault(m.group(1), []).append(name)
    removed = []
    for tag, names in by_tag.items():
        links = subprocess.run(["ip", "-o", "link", "show"], capture_output=True,
                               text=True).stdout
        ports = re.findall(rf"^\d+: (tfs{tag}b\d+)[@:]", links, re.M)
        hosts = {ns: {"netns": ns, "bridge_port": "", "shm": f"/dev/shm/{ns}"} for ns in names}
        for i, port in enumerate(ports):
            hosts[f"port{i}"] = {"netns": "", "bridge_port": port, "shm": ""}
        netemu.teardown({"kind": "emulated", "hosts": hosts, "bridge": f"tfs{tag}br"})
        removed += names
    return removed


class DaskHosts:
    """A scheduler on host "sched" and `workers` single-threaded workers on hosts "w1".."wN".
    workdir: the processes' logs (`<host>.log`) and the workers' local directories. env: the
    environment of every process started here (TMPDIR: where the workers' flights run)."""

    def __init__(self, prefix, workers, workdir, env=None, subnet="198.18.2.0/24",
                 start_timeout_s=90.0):
        self.prefix = prefix
        self.workdir = os.path.abspath(workdir)
        self.env = dict(env if env is not None else os.environ)
        self.start_timeout_s = start_timeout_s
        net = ipaddress.IPv4Network(subnet)
        addresses = [str(a) for a in list(net.hosts())[:workers + 1]]
        self.roles = ["sched"] + [f"w{i}" for i in range(1, workers + 1)]
        self.names = {role: f"{prefix}{os.getpid()}-{role}" for role in self.roles}
        self.addresses = dict(zip(self.roles, addresses))
        self.address = f"tcp://{self.addresses['sched']}:{SCHEDULER_PORT}"
        spec = types.SimpleNamespace(
            subnet=subnet, discovery="multicast",
            hosts=[types.SimpleNamespace(name=self.names[r], address=self.addresses[r])
                   for r in self.roles])
        self.network = netemu.EmulatedNetwork(spec, self.workdir, qos_file=None)
        self.procs = {}  # role -> Popen

    # -- lifetime ------------------------------------------------------------------------------
    def __enter__(self):
        try:
            self.start()
        except BaseException:
            self.stop()
            raise
        return self

    def __exit__(self, *exc):
        self.stop()

    def start(self):
        """Makes the hosts, starts the scheduler and the workers, and returns once every
        worker has registered with the scheduler. Raises RuntimeError (with the logs' tails)
        when one exits or does not register in start_timeout_s."""
        os.makedirs(self.workdir, exist_ok=True)
        self.network.setup()
        self._spawn("sched", dask_command("scheduler") + [
            "--host", self.addresses["sched"], "--port", str(SCHEDULER_PORT), "--no-dashboard"])
        for role in self.roles[1:]:
            local = os.path.join(self.workdir, f"{role}-local")
            os.makedirs(local, exist_ok=True)
            self._spawn(role, dask_command("worker") + [
                self.address, "--nworkers", "1", "--nthreads", "1",
                "--host", self.addresses[role], "--no-dashboard", "--name", role,
                "--local-directory", local, "--death-timeout", "60"])
        deadline = time.monotonic() + self.start_timeout_s
        while self.registered() < len(self.roles) - 1:
            for role, proc in self.procs.items():
                if proc.poll() is not None:
                    raise RuntimeError(f"dask on {role} exited with {proc.returncode}:\n"
                                       f"{self.log_tail(role)}")
            if time.monotonic() > deadline:
                raise RuntimeError(
                    f"{self.registered()} of {len(self.roles) - 1} worker(s) registered with "
                    f"the scheduler after {self.start_timeout_s:.0f} s:\n" +
                    "\n".join(self.log_tail(r) for r in self.roles))
            time.sleep(0.2)

    def stop(self):
        """SIGTERM to every process started here, SIGKILL after 10 s, then the namespaces go
        (with whatever still runs in them). Safe to call more than once."""
        for proc in self.procs.values():
            if proc.poll() is None:
                try:
                    proc.send_signal(signal.SIGTERM)
                except OSError:
                    pass
        deadline = time.monotonic() + 10.0
        for proc in self.procs.values():
            try:
                proc.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        self.network.teardown()

    # -- use -----------------------------------------------------------------------------------
    def wrap(self, role, argv):
        """argv run on host `role` (its network namespace and /dev/shm)."""
        return self.network.wrap(self.names[role], argv)

    def netns_inodes(self):
        """{inode of the host's network namespace: role}: `readlink /proc/PID/ns/net` of a
        process says on which host it ran (net:[INODE])."""
        return {os.stat(f"/run/netns/{self.network.hosts[self.names[r]]['netns']}").st_ino: r
                for r in self.roles}

    def registered(self):
        """Workers that have registered with the scheduler (its log)."""
        try:
            with open(os.path.join(self.workdir, "sched.log"), errors="replace") as f:
                return f.read().count("Register worker")
        except FileNotFoundError:
            return 0

    def log_tail(self, role, lines=15):
        try:
            with open(os.path.join(self.workdir, f"{role}.log"), errors="replace") as f:
                text = f.read()
        except FileNotFoundError:
            text = ""
        return f"--- {role}.log\n" + "\n".join(text.rstrip().splitlines()[-lines:])

    def _spawn(self, role, argv):
        with open(os.path.join(self.workdir, f"{role}.log"), "ab") as log:
            self.procs[role] = subprocess.Popen(
                self.wrap(role, argv), stdout=log, stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL, env=self.env, cwd=self.workdir)
