"""DDS domains per mission on one machine: a lock per domain, held for the mission's lifetime.

A DDS domain is shared by every process of the machine, so two missions on the same domain id
see each other's topics. Every supervisor run (`fly`, `up`, each flight of `experiment
--distributed`) holds the lock of its domain from before its first service starts until its
last one has stopped:

  LOCK_DIR/domain-<N>.lock   flock(2)'ed (exclusive) by the holder; its content (one JSON
                             object) names the holder: pid, kind (fly | up | experiment),
                             description, params, run_dir, started_at, argv, user

LOCK_DIR is TRUSTFLY_DOMAIN_LOCK_DIR, else /tmp/trustfly-domains (machine-wide like the domains
themselves: a per-user XDG_RUNTIME_DIR would let two users pick the same domain). The kernel
drops a flock when its holder dies, however it dies, so the lock of a dead pid is free again at
once and the next mission takes it over (its file's content is overwritten). The content says
who holds the domain only while the file is locked.

Besides the lock, a domain counts as used by a running trustfly mission when a trustfly service
process (trustfly-sim, -perception, -trust, -planner, -operator) runs with that ROS_DOMAIN_ID and
its working directory is a run dir (holds supervisor.json): services left running by a killed
supervisor, or a mission of a tree whose supervisor takes no lock. Seen through /proc (processes
of other users are skipped when /proc does not let us read them).

  acquire(N, mission)  the domain N for this mission, or DomainBusy naming the running mission
  allocate(mission)    the first free domain of AUTO_DOMAINS (locked, no trustfly mission on it,
                       no DDS participant bound to its discovery ports on this machine's
                       network namespace), or NoFreeDomain
Python 3 standard library only.
"""
import errno
import fcntl
import json
import os
import pwd
import sys
import time

MAX_DOMAIN = 232   # Fast DDS's default port mapping: 7400 + 250 * domain + offsets < 65536
# Domains `allocate` picks from, in order. Left out: 0 (everyone's default, the DDS tests'),
# 1-29 (small ids people give their own robots), and the fixed domains of the test suite:
# 60-64 (security), 92 (bad_input), 93 (bridge), 94 (replay), 110-114 (faults), 120-125 (supervisor missions,
# bench loop), 150-229 (Cyclone interop, 150 + pid % 80).
AUTO_DOMAINS = tuple(range(30, 60)) + tuple(range(126, 150))
SERVICE_EXECUTABLES = ("trustfly-sim", "trustfly-perception", "trustfly-trust",
                       "trustfly-planner", "trustfly-operator")
DEFAULT_LOCK_DIR = "/tmp/trustfly-domains"


def lock_dir():
    return os.environ.get("TRUSTFLY_DOMAIN_LOCK_DIR") or DEFAULT_LOCK_DIR


def lock_path(domain, directory=None):
    return os.path.join(directory or lock_dir(), f"domain-{domain}.lock")


def check_domain(domain, what="domain"):
    """The domain as an int in [0, MAX_DOMAIN], else ValueError naming `what`."""
    try:
        d = int(str(domain).strip())
    except ValueError:
        raise ValueError(f"{what} '{domain}' is not an integer in [0, {MAX_DOMAIN}]") from None
    if not 0 <= d <= MAX_DOMAIN:
        raise ValueError(f"{what} {d} is outside [0, {MAX_DOMAIN}]")
    return d


def format_time(epoch):
    return time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(epoch)) if epoch else "?"


def describe(holder):
    """One line for a holder (lock content or a mission found through /proc)."""
    if not holder:
        return "a process whose lock file names no mission yet"
    parts = [f"pid {holder.get('pid', '?')}"]
    what = holder.get("kind") or ""
    if holder.get("description"):
        what = f"{what}: {holder['description']}" if what else holder["description"]
    if what:
        parts[0] += f" ({what})"
    started = holder.get("started_at")
    if started:
        parts.append(f"started {format_time(started)} ({max(0, time.time() - started):.0f} s ago)")
    if holder.get("run_dir"):
        parts.append(f"run dir {holder['run_dir']}")
    if holder.get("user"):
        parts.append(f"user {holder['user']}")
    return ", ".join(parts)


def mission_description(params):
    """'sparse forest, trust-aware, pilot synthetic:1, seed 1, lockstep' from launch params."""
    p = params or {}
    bits = []
    if p.get("forest") is not None:
        bits.append(f"{p['forest']} forest")
    if p.get("method") is not None:
        bits.append(str(p["method"]))
    if p.get("pilot") is not None:
        bits.append(f"pilot {p['pilot']}")
    if p.get("seed") is not None:
        bits.append(f"seed {p['seed']}")
    if p.get("speed") is not None:
        bits.append(str(p["speed"]))
    return ", ".join(bits)


def mission_info(kind, description="", run_dir=None, params=None, **extra):
    """The holder record written into the lock file."""
    try:
        user = pwd.getpwuid(os.getuid()).pw_name
    except KeyError:
        user = str(os.getuid())
    info = {"pid": os.getpid(), "kind": kind, "description": description,
            "params": {k: v for k, v in (params or {}).items()
                       if isinstance(v, (str, int, float, bool))},
            "run_dir": os.path.abspath(run_dir) if run_dir else None,
            "started_at": time.time(), "user": user, "argv": list(sys.argv)}
    info.update(extra)
    return info


class DomainBusy(Exception):
    """The domain is held by a running trustfly mission (the lock, or its services)."""

    def __init__(self, domain, holders, orphans=False):
        self.domain = domain
        self.holders = holders          # [holder dict]
        self.orphans = orphans          # True: services found through /proc, no lock held
        super().__init__(self.summary())

    def summary(self):
        if self.orphans:
            return (f"DDS domain {self.domain} is used by the services of a running trustfly "
                    f"mission: {describe(self.holders[0])}")
        return (f"DDS domain {self.domain} is held by a running trustfly mission: "
                f"{describe(self.holders[0] if self.holders else None)}")

    def message(self, avoid_hint=""):
        """The full message: who holds it, how to join it, how to avoid it."""
        lines = [self.summary()]
        for h in self.holders[1:]:
            lines.append(f"  and {describe(h)}")
        for h in self.holders:
            if h.get("services"):
                lines.append("  services on the domain: " + ", ".join(
                    f"{s['name']} (pid {s['pid']})" for s in h["services"]))
            if self.orphans and h.get("run_dir"):
                state = ("its supervisor runs" if h.get("supervisor_alive") else
                         "its supervisor is gone")
                lines.append(f"  {state}; stop it: orchestration/trustfly down --run-dir "
                             f"{h['run_dir']}")
        lines.append(f"  join it:  ROS_DOMAIN_ID={self.domain} ros2 topic list")
        if avoid_hint:
            lines.append(f"  avoid it: {avoid_hint}")
        return "\n".join(lines)


class NoFreeDomain(Exception):
    pass


class DomainLease:
    """A held domain: the flock'ed lock file stays open until release() (or the process ends)."""

    def __init__(self, domain, fd, path, info, source):
        self.domain = domain
        self.fd = fd
        self.path = path
        self.info = info
        self.source = source    # "free" | "--domain" | "ROS_DOMAIN_ID" | "launch file" | "default"

    @property
    def held(self):
        return self.fd is not None

    def update(self, **fields):
        """Rewrites the holder record (e.g. the pid after a fork, the supervisor's run dir)."""
        if self.fd is None:
            return
        self.info.update(fields)
        write_info(self.fd, dict(self.info, domain=self.domain))

    def release(self):
        """Closes the lock file. Never LOCK_UN: a forked copy of the descriptor (up --detach)
        shares the lock, and only the last close of it frees the domain."""
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()

    def __del__(self):
        try:
            self.release()
        except Exception:
            pass


def write_info(fd, info):
    data = (json.dumps(info, sort_keys=True) + "\n").encode()
    os.ftruncate(fd, 0)
    os.pwrite(fd, data, 0)


def read_holder(path, wait_s=1.0):
    """The holder record of a lock file; retried for up to wait_s while the holder is writing
    it (a lock taken an instant ago may still be empty). None if it stays unreadable."""
    deadline = time.monotonic() + wait_s
    while True:
        try:
            with open(path, encoding="utf-8") as f:
                text = f.read()
            doc = json.loads(text) if text.strip() else None
            if isinstance(doc, dict):
                return doc
        except (OSError, ValueError):
            pass
        if time.monotonic() >= deadline:
            return None
        time.sleep(0.05)


def open_lock(domain, directory=None):
    directory = directory or lock_dir()
    if not os.path.isdir(directory):
        try:
            os.makedirs(directory, exist_ok=True)
            os.chmod(directory, 0o1777)      # every user's missions share the machine's domains
        except PermissionError:
            pass
    path = lock_path(domain, directory)
    fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o666)
    try:
        if os.fstat(fd).st_uid == os.getuid():
            os.fchmod(fd, 0o666)            # the next holder may be another user
    except OSError:
        pass
    return fd, path


def try_lock(domain, directory=None):
    """(fd, path) with the flock taken, or (None, path) when another process holds it."""
    fd, path = open_lock(domain, directory)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as e:
        os.close(fd)
        if e.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            return None, path
        raise
    return fd, path


def holder(domain, directory=None):
    """The record of the mission holding the domain's lock, {} if held but not yet described,
    None if nobody holds it."""
    fd, path = try_lock(domain, directory)
    if fd is not None:
        os.close(fd)
        return None
    return read_holder(path) or {}


def pid_alive(pid):
    try:
        os.kill(int(pid), 0)
    except PermissionError:
        return True                      # runs, as another user
    except (OSError, TypeError, ValueError):
        return False
    return True


# ---- trustfly missions seen through /proc --------------------------------------------------------
def _read(path, binary=False):
    with open(path, "rb" if binary else "r") as f:
        return f.read()


def running_missions():
    """{domain: [mission]}: trustfly service processes whose working directory is a run dir,
    grouped by run dir. mission = {"run_dir", "pid" (supervisor's), "supervisor_pid",
    "supervisor_alive", "kind", "description", "started_at", "services": [{"name", "pid"}]}."""
    found = {}
    try:
        pids = [int(p) for p in os.listdir("/proc") if p.isdigit()]
    except OSError:
        return {}
    me = os.getpid()
    for pid in pids:
        if pid == me:
            continue
        try:
            argv0 = _read(f"/proc/{pid}/cmdline", True).split(b"\0", 1)[0].decode(errors="replace")
            name = os.path.basename(argv0)
            if name not in SERVICE_EXECUTABLES:
                continue
            cwd = os.readlink(f"/proc/{pid}/cwd")
            if not os.path.isfile(os.path.join(cwd, "supervisor.json")):
                continue
            env = _read(f"/proc/{pid}/environ", True).split(b"\0")
            stat = _read(f"/proc/{pid}/stat")
        except (OSError, ValueError):
            continue                     # gone meanwhile, or not ours to read
        if stat.rsplit(")", 1)[-1].split()[0] == "Z":
            continue
        domain = 0
        for item in env:
            if item.startswith(b"ROS_DOMAIN_ID="):
                try:
                    domain = int(item.split(b"=", 1)[1] or b"0")
                except ValueError:
                    domain = -1
        found.setdefault(domain, {}).setdefault(cwd, []).append({"name": name, "pid": pid})
    out = {}
    for domain, by_dir in found.items():
        for run_dir, services in by_dir.items():
            doc = {}
            try:
                doc = json.loads(_read(os.path.join(run_dir, "supervisor.json")))
            except (OSError, ValueError):
                pass
            sup_pid = doc.get("pid")
            alive = bool(sup_pid) and pid_alive(sup_pid)
            params = (doc.get("launch") or {}).get("params") or {}
            out.setdefault(domain, []).append({
                "run_dir": run_dir, "pid": sup_pid, "supervisor_pid": sup_pid,
                "supervisor_alive": alive,
                "kind": (doc.get("launch") or {}).get("name", ""),
                "description": mission_description(params),
                "started_at": doc.get("started_at"),
                "services": sorted(services, key=lambda s: s["pid"])})
    return out


# ---- DDS participants bound on this machine ------------------------------------------------------
def bound_udp_ports():
    """Local UDP ports with a socket bound, from /proc/net/udp and udp6 (this network
    namespace)."""
    ports = set()
    for table in ("/proc/net/udp", "/proc/net/udp6"):
        try:
            lines = _read(table).splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            if len(fields) > 1 and ":" in fields[1]:
                try:
                    ports.add(int(fields[1].rsplit(":", 1)[1], 16))
                except ValueError:
                    pass
    return ports


def participant_ports(domain, participants=32):
    """Fast DDS's / the RTPS default ports of a domain: discovery multicast (7400 + 250 d) and
    the metatraffic unicast port of participants 0..participants-1 (7410 + 250 d + 2 p)."""
    base = 7400 + 250 * domain
    return {base} | {base + 10 + 2 * p for p in range(participants)}


# ---- taking a domain -----------------------------------------------------------------------------
def acquire(domain, mission, source="--domain", directory=None, missions=None):
    """Takes the lock of `domain` for `mission` (mission_info()). DomainBusy when a running
    trustfly mission holds the lock or has services on the domain. `missions`: the
    running_missions() table to use (default: read now)."""
    domain = check_domain(domain)
    fd, path = try_lock(domain, directory)
    if fd is None:
        found = read_holder(path)
        if found is None or not pid_alive(found.get("pid")):
            # held an instant with no live holder on record: a probe (free_domain); retry
            time.sleep(0.05)
            fd, path = try_lock(domain, directory)
        if fd is None:
            raise DomainBusy(domain, [found or read_holder(path) or {}])
    table = running_missions() if missions is None else missions
    if table.get(domain):
        os.close(fd)
        raise DomainBusy(domain, table[domain], orphans=True)
    info = dict(mission, domain=domain, source=source)
    write_info(fd, info)
    return DomainLease(domain, fd, path, info, source)


def free_domain(directory=None, exclude=(), missions=None, ports=None):
    """The first domain of AUTO_DOMAINS that allocate() would take now (not taken), or None."""
    table = running_missions() if missions is None else missions
    bound = bound_udp_ports() if ports is None else ports
    for d in AUTO_DOMAINS:
        if d in exclude or table.get(d) or participant_ports(d) & bound:
            continue
        fd, _ = try_lock(d, directory)
        if fd is not None:
            os.close(fd)
            return d
    return None


def allocate(mission, directory=None, wait_s=0.0, missions=None, ports=None, candidates=None):
    """Takes the first free domain of `candidates` (default AUTO_DOMAINS): its lock is free, no
    trustfly mission runs on it and no DDS participant of this machine is bound to its
    discovery ports. Waits up to wait_s for one to become free; NoFreeDomain after that."""
    deadline = time.monotonic() + wait_s
    candidates = AUTO_DOMAINS if candidates is None else tuple(candidates)
    while True:
        table = running_missions() if missions is None else missions
        bound = bound_udp_ports() if ports is None else ports
        skipped = 0
        for d in candidates:
            if table.get(d) or participant_ports(d) & bound:
                skipped += 1
                continue
            fd, path = try_lock(d, directory)
            if fd is None:
                continue
            info = dict(mission, domain=d, source="free")
            write_info(fd, info)
            return DomainLease(d, fd, path, info, "free")
        if time.monotonic() >= deadline:
            raise NoFreeDomain(
                f"no free DDS domain among {ranges_text(candidates)}: "
                f"{len(candidates) - skipped} held by trustfly missions (locks in "
                f"{directory or lock_dir()}), {skipped} in use by other DDS participants or "
                "services; give one with --domain N")
        time.sleep(0.5)


def ranges_text(domains):
    """'30-59, 126-149' for a sorted tuple of ints."""
    out, start, prev = [], None, None
    for d in sorted(domains):
        if start is None:
            start = prev = d
        elif d == prev + 1:
            prev = d
        else:
            out.append(f"{start}-{prev}" if prev != start else str(start))
            start = prev = d
    if start is not None:
        out.append(f"{start}-{prev}" if prev != start else str(start))
    return ", ".join(out)
