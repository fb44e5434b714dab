"""Launch files: load, substitute, validate (every error names the key it is about).

A launch file is YAML (schema in the package docstring and the README). Loading goes:
  1. parse the YAML (any parse error is a LaunchError naming the file and line),
  2. resolve `params` (defaults from the file, overrides from `up --set K=V`),
  3. substitute `${name}` in every string value below the top level keys (see substitute()),
  4. validate keys, types and ranges into plain dataclasses (Launch, Service, ...).
"""
import ipaddress
import os
import re
from dataclasses import dataclass, field

import yaml


class LaunchError(Exception):
    """A launch file that cannot be used; the message names the file and the key."""


NAME_RE = re.compile(r"^[a-z][a-z0-9_-]{0,23}$")
LAUNCH_NAME_RE = re.compile(r"^[a-z][a-z0-9_-]{0,47}$")
HOST_RE = re.compile(r"^[a-z][a-z0-9]{0,9}$")
VAR_RE = re.compile(r"\$\{([A-Za-z_][A-Za-z0-9_]*)\}")
MAX_SERVICES = 30          # exit codes 10+i and 40+i must stay apart (package docstring)
DISCOVERY_SERVICE = "discovery"
DISCOVERY_MODES = ("multicast", "peers", "server")


@dataclass
class RestartPolicy:
    budget: int = 3                      # restarts allowed over the run (0: never restart)
    backoff_s: float = 0.5               # restart k (k = 1, 2, ...) waits backoff_s * 2^(k-1)
    backoff_max_s: float = 8.0           # ... capped here
    no_restart_exit_codes: tuple = (2,)  # 2 = bad flags or config: retrying cannot help

    def delay_s(self, restart_number):
        return min(self.backoff_max_s, self.backoff_s * 2 ** max(0, restart_number - 1))


@dataclass
class Readiness:
    matched: dict = field(default_factory=dict)  # endpoint ("pub rt/...") -> minimum matches
    log: str = ""                                # text the incarnation's log must contain
    timeout_s: float = 60.0


@dataclass
class Service:
    name: str
    executable: str
    args: list
    index: int                     # position in the launch file (exit codes 10+i / 40+i)
    config: str = ""
    env: dict = field(default_factory=dict)
    host: str = ""                 # "" = this machine (no emulated host)
    ready: Readiness = field(default_factory=Readiness)
    restart: RestartPolicy = field(default_factory=RestartPolicy)
    status_file: bool = True       # pass --status-file / --status-period-s
    mission_end: bool = False      # its exit with 0 ends the run successfully
    interactive: bool = False      # stdin/stdout stay on the terminal (keyboard pilot)
    critical: bool = True          # False: failing for good (or never ready) ends only itself

    def argv(self):
        a = [self.executable] + list(self.args)
        if self.config:
            a += ["--config", self.config]
        return a


@dataclass
class Host:
    name: str
    address: str


@dataclass
class Network:
    discovery: str = ""            # "" (one host, loopback) | multicast | peers | server
    subnet: str = "10.77.0.0/24"
    hosts: list = field(default_factory=list)     # [Host]
    server_host: str = ""
    server_port: int = 11811

    def host(self, name):
        return next(h for h in self.hosts if h.name == name)


@dataclass
class Launch:
    name: str
    path: str
    services: list                 # [Service], in start order
    params: dict
    domain_id: object = None       # int or None (then ROS_DOMAIN_ID or 0)
    network: Network = field(default_factory=Network)
    status_period_s: float = 0.25
    grace_s: float = 10.0
    timeout_s: object = None       # wall-clock budget of the whole run, or None
    description: str = ""

    def service(self, name):
        return next(s for s in self.services if s.name == name)


# ---- substitution ------------------------------------------------------------------------------
def substitute(value, variables, where):
    """${name} -> variables[name] in strings, recursively. A string that is exactly one ${name}
    takes the variable's own type (number, list, bool); inside lists, such a list variable is
    spliced into the list (so `${lockstep_flag}` with [] or [--lockstep] adds 0 or 1 args).
    `$$` is a literal `$`."""
    if isinstance(value, dict):
        return {k: substitute(v, variables, f"{where}.{k}") for k, v in value.items()}
    if isinstance(value, list):
        out = []
        for i, item in enumerate(value):
            v = substitute(item, variables, f"{where}[{i}]")
            if isinstance(item, str) and VAR_RE.fullmatch(item) and isinstance(v, list):
                out.extend(v)
            else:
                out.append(v)
        return out
    if not isinstance(value, str):
        return value
    m = VAR_RE.fullmatch(value)
    if m:
        return lookup(m.group(1), variables, where)

    def one(match):
        v = lookup(match.group(1), variables, where)
        if isinstance(v, (list, dict)):
            raise LaunchError(f"{where}: ${{{match.group(1)}}} is a list; it can only stand alone")
        return str(v).lower() if isinstance(v, bool) else str(v)
    parts = value.split("$$")
    return "$".join(VAR_RE.sub(one, p) for p in parts)


def lookup(name, variables, where):
    if name not in variables:
        raise LaunchError(f"{where}: unknown variable ${{{name}}} (known: "
                          f"{', '.join(sorted(variables))})")
    return variables[name]


def parse_set(text):
    """`K=V` from the command line; V is read as a YAML value (1 -> int, [] -> list)."""
    if "=" not in text:
        raise LaunchError(f"--set '{text}': expected KEY=VALUE")
    k, v = text.split("=", 1)
    try:
        value = yaml.safe_load(v) if v.strip() else ""
    except yaml.YAMLError:
        value = v
    return k.strip(), "" if value is None else value


# ---- validation helpers -------------------------------------------------------------------------
class Checker:
    def __init__(self, path):
        self.path = path

    def fail(self, key, msg):
        raise LaunchError(f"{self.path}: {key}: {msg}")

    def mapping(self, value, key, allowed, required=()):
        if not isinstance(value, dict):
            self.fail(key, f"expected a mapping, got {type_name(value)}")
        for k in value:
            if not isinstance(k, str):
                self.fail(key, f"key {k!r} is not a string")
            if k not in allowed:
                self.fail(f"{key}.{k}" if key else k,
                          f"unknown key (allowed: {', '.join(sorted(allowed))})")
        for k in required:
            if k not in value:
                self.fail(f"{key}.{k}" if key else k, "missing (required)")
        return value

    def string(self, value, key, pattern=None, empty=False):
        if not isinstance(value, str) or (not empty and not value):
            self.fail(key, f"expected a non-empty string, got {type_name(value)}")
        if pattern is not None and not pattern.fullmatch(value):
            self.fail(key, f"'{value}' does not match {pattern.pattern}")
        return value

    def boolean(self, value, key):
        if not isinstance(value, bool):
            self.fail(key, f"expected true or false, got {type_name(value)}")
        return value

    def integer(self, value, key, lo, hi):
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, f"expected an integer, got {type_name(value)}")
        if not lo <= value <= hi:
            self.fail(key, f"{value} is outside [{lo}, {hi}]")
        return value

    def number(self, value, key, lo, hi=float("inf"), lo_open=False):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, f"expected a number, got {type_name(value)}")
        if value != value or value > hi or value < lo or (lo_open and value == lo):
            self.fail(key, f"{value} is outside {'(' if lo_open else '['}{lo}, {hi}]")
        return float(value)

    def scalar_str(self, value, key):
        if isinstance(value, bool):
            return "true" if value else "false"
        if isinstance(value, (str, int, float)):
            return str(value)
        self.fail(key, f"expected a string or number, got {type_name(value)}")


def type_name(v):
    return {dict: "a mapping", list: "a list", str: "a string", bool: "a boolean",
            int: "an integer", float: "a number", type(None): "nothing (null)"}.get(
                type(v), type(v).__name__) + (f" ({v!r})" if isinstance(v, (str, int, float))
                                               and not isinstance(v, bool) else "")


TOP_KEYS = {"name", "description", "params", "domain_id", "hosts", "network", "status_period_s",
            "grace_s", "timeout_s", "restart", "services"}
SERVICE_KEYS = {"name", "executable", "args", "config", "env", "host", "ready", "restart",
                "status_file", "mission_end", "interactive", "enabled", "critical"}
RESTART_KEYS = {"budget", "backoff_s", "backoff_max_s", "no_restart_exit_codes"}
READY_KEYS = {"matched", "log", "timeout_s"}
NETWORK_KEYS = {"discovery", "subnet", "server"}


def restart_policy(c, value, key, base):
    if value is False:
        return RestartPolicy(0, base.backoff_s, base.backoff_max_s, base.no_restart_exit_codes)
    c.mapping(value, key, RESTART_KEYS)
    p = RestartPolicy(base.budget, base.backoff_s, base.backoff_max_s, base.no_restart_exit_codes)
    if "budget" in value:
        p.budget = c.integer(value["budget"], f"{key}.budget", 0, 1000)
    if "backoff_s" in value:
        p.backoff_s = c.number(value["backoff_s"], f"{key}.backoff_s", 0.0, 3600.0)
    if "backoff_max_s" in value:
        p.backoff_max_s = c.number(value["backoff_max_s"], f"{key}.backoff_max_s", 0.0, 3600.0)
    if "no_restart_exit_codes" in value:
        codes = value["no_restart_exit_codes"]
        if not isinstance(codes, list):
            c.fail(f"{key}.no_restart_exit_codes", f"expected a list, got {type_name(codes)}")
        p.no_restart_exit_codes = tuple(
            c.integer(x, f"{key}.no_restart_exit_codes[{i}]", 1, 255) for i, x in enumerate(codes))
    return p


def readiness(c, value, key, has_status_file):
    r = Readiness()
    if value is None:
        return r
    c.mapping(value, key, READY_KEYS)
    if "timeout_s" in value:
        r.timeout_s = c.number(value["timeout_s"], f"{key}.timeout_s", 0.0, 3600.0, lo_open=True)
    if "log" in value:
        r.log = c.string(value["log"], f"{key}.log")
    m = value.get("matched")
    if m is not None:
        if not has_status_file:
            c.fail(f"{key}.matched", "needs the status file (status_file: true)")
        if isinstance(m, list):
            r.matched = {c.string(e, f"{key}.matched[{i}]"): 1 for i, e in enumerate(m)}
        elif isinstance(m, dict):
            r.matched = {c.string(k, f"{key}.matched"): c.integer(v, f"{key}.matched.{k}", 1, 1000)
                         for k, v in m.items()}
        else:
            c.fail(f"{key}.matched", f"expected a list of endpoints or a mapping endpoint -> "
                                     f"minimum count, got {type_name(m)}")
        for ep in r.matched:
            if not (ep.startswith("pub ") or ep.startswith("sub ")):
                c.fail(f"{key}.matched", f"endpoint '{ep}' must read 'pub TOPIC' or 'sub TOPIC' "
                                         "(as in the service's status file)")
    return r


def resolve_executable(exe, launch_dir):
    if "/" not in exe:
        return exe              # looked up on PATH when started
    return exe if os.path.isabs(exe) else os.path.normpath(os.path.join(launch_dir, exe))


def load(path, overrides=None, builtins=None):
    """Reads and validates a launch file. overrides: {param: value} (from --set); builtins:
    {run_dir, root, build} (and anything else the caller wants to offer as ${name})."""
    path = os.path.abspath(path)
    try:
        with open(path, encoding="utf-8") as f:
            raw = yaml.safe_load(f)
    except OSError as e:
        raise LaunchError(f"{path}: cannot read ({e.strerror})")
    except yaml.YAMLError as e:
        raise LaunchError(f"{path}: not valid YAML: {e}")
    return from_dict(raw, path, overrides, builtins)


def from_dict(raw, path, overrides=None, builtins=None):
    c = Checker(path)
    if raw is None:
        c.fail("(top level)", "the file is empty")
    c.mapping(raw, "", TOP_KEYS, required=("services",))
    variables = dict(builtins or {})
    variables.setdefault("launch_dir", os.path.dirname(path))
    params = raw.get("params") or {}
    c.mapping(params, "params", set(params))
    overrides = dict(overrides or {})
    for k in overrides:
        if k not in params:
            c.fail(f"params.{k}", "unknown parameter given with --set (declared: "
                                  f"{', '.join(sorted(params)) or 'none'})")
    resolved = {}
    for k, v in params.items():
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", k):
            c.fail(f"params.{k}", "a parameter name is letters, digits and _")
        if k in variables:
            c.fail(f"params.{k}", f"'{k}' is a built-in variable")
        v = overrides.get(k, v)
        if v is None or isinstance(v, dict):
            c.fail(f"params.{k}", f"expected a string, number, boolean or list, got {type_name(v)}")
        try:
            resolved[k] = substitute(v, {**variables, **resolved}, f"params.{k}")
        except LaunchError as e:
            raise LaunchError(f"{path}: {e}")
    variables.update(resolved)
    try:
        doc = {k: (substitute(v, variables, k) if k not in ("params", "name") else v)
               for k, v in raw.items()}
    except LaunchError as e:
        raise LaunchError(f"{path}: {e}")

    name = doc.get("name", os.path.splitext(os.path.basename(path))[0])
    c.string(name, "name", LAUNCH_NAME_RE)
    launch = Launch(name=name, path=path, services=[], params=resolved)
    if "description" in doc:
        launch.description = c.string(doc["description"], "description", empty=True)
    if doc.get("domain_id") is not None:
        launch.domain_id = c.integer(doc["domain_id"], "domain_id", 0, 232)
    if "status_period_s" in doc:
        launch.status_period_s = c.number(doc["status_period_s"], "status_period_s", 0.0, 60.0,
                                          lo_open=True)
    if "grace_s" in doc:
        launch.grace_s = c.number(doc["grace_s"], "grace_s", 0.0, 600.0)
    if doc.get("timeout_s") is not None:
        launch.timeout_s = c.number(doc["timeout_s"], "timeout_s", 0.0, 7 * 24 * 3600.0,
                                    lo_open=True)
    base_restart = restart_policy(c, doc["restart"], "restart", RestartPolicy()) \
        if "restart" in doc else RestartPolicy()

    net = launch.network
    hosts = doc.get("hosts")
    if hosts is not None:
        c.mapping(hosts, "hosts", set(hosts))
        if not hosts:
            c.fail("hosts", "empty; leave it out for one host")
        netdoc = doc.get("network")
        if netdoc is None:
            c.fail("network", "missing (required with hosts: says how they discover each other)")
        c.mapping(netdoc, "network", NETWORK_KEYS, required=("discovery",))
        net.discovery = c.string(netdoc["discovery"], "network.discovery")
        if net.discovery not in DISCOVERY_MODES:
            c.fail("network.discovery", f"'{net.discovery}' is not one of "
                                        f"{', '.join(DISCOVERY_MODES)}")
        if "subnet" in netdoc:
            net.subnet = c.string(netdoc["subnet"], "network.subnet")
        try:
            subnet = ipaddress.IPv4Network(net.subnet)
        except ValueError as e:
            c.fail("network.subnet", f"'{net.subnet}' is not an IPv4 network ({e})")
        if subnet.num_addresses < len(hosts) + 12:
            c.fail("network.subnet", f"{net.subnet} is too small for {len(hosts)} hosts")
        used = set()
        for i, (hname, hdoc) in enumerate(hosts.items()):
            c.string(hname, f"hosts.{hname}", HOST_RE)
            hdoc = {} if hdoc is None else hdoc
            c.mapping(hdoc, f"hosts.{hname}", {"address"})
            if "address" in hdoc:
                a = c.string(hdoc["address"], f"hosts.{hname}.address")
                try:
                    addr = ipaddress.IPv4Address(a)
                except ValueError:
                    c.fail(f"hosts.{hname}.address", f"'{a}' is not an IPv4 address")
                if addr not in subnet or addr in (subnet.network_address, subnet.broadcast_address):
                    c.fail(f"hosts.{hname}.address", f"{a} is not a host address of {net.subnet}")
            else:
                addr = subnet.network_address + 10 + i
            if addr in used:
                c.fail(f"hosts.{hname}.address", f"{addr} is used twice")
            used.add(addr)
            net.hosts.append(Host(hname, str(addr)))
        if net.discovery == "server":
            server = netdoc.get("server")
            if server is None:
                c.fail("network.server", "missing (required with discovery: server)")
            c.mapping(server, "network.server", {"host", "port"}, required=("host",))
            net.server_host = c.string(server["host"], "network.server.host")
            if net.server_host not in hosts:
                c.fail("network.server.host", f"'{net.server_host}' is not one of hosts "
                                              f"({', '.join(hosts)})")
            if "port" in server:
                net.server_port = c.integer(server["port"], "network.server.port", 1024, 65535)
        elif "server" in netdoc:
            c.fail("network.server", "only with discovery: server")
    elif "network" in doc:
        c.fail("network", "only with hosts (one host always stays on loopback)")

    services = doc["services"]
    if not isinstance(services, list) or not services:
        c.fail("services", f"expected a non-empty list, got {type_name(services)}")
    if len(services) > MAX_SERVICES - (1 if net.discovery == "server" else 0):
        c.fail("services", f"at most {MAX_SERVICES} services")
    offset = 1 if net.discovery == "server" else 0   # the discovery server is service 0
    seen = set()
    for i, sdoc in enumerate(services):
        key = f"services[{i}]"
        c.mapping(sdoc, key, SERVICE_KEYS, required=("name", "executable"))
        sname = c.string(sdoc["name"], f"{key}.name", NAME_RE)
        key = f"services[{i}] ({sname})"
        if sname in seen:
            c.fail(f"{key}.name", f"'{sname}' is used twice")
        if sname == DISCOVERY_SERVICE and net.discovery == "server":
            c.fail(f"{key}.name", f"'{DISCOVERY_SERVICE}' is the supervisor's discovery server")
        seen.add(sname)
        exe = resolve_executable(c.string(sdoc["executable"], f"{key}.executable"),
                                 os.path.dirname(path))
        args = sdoc.get("args", [])
        if not isinstance(args, list):
            c.fail(f"{key}.args", f"expected a list, got {type_name(args)}")
        args = [c.scalar_str(a, f"{key}.args[{j}]") for j, a in enumerate(args)]
        svc = Service(name=sname, executable=exe, args=args, index=i + offset)
        if "config" in sdoc:
            svc.config = c.string(sdoc["config"], f"{key}.config")
        env = sdoc.get("env", {})
        c.mapping(env, f"{key}.env", set(env))
        for k, v in env.items():
            if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", k):
                c.fail(f"{key}.env.{k}", "not a valid environment variable name")
            svc.env[k] = c.scalar_str(v, f"{key}.env.{k}")
        if "status_file" in sdoc:
            svc.status_file = c.boolean(sdoc["status_file"], f"{key}.status_file")
        if "mission_end" in sdoc:
            svc.mission_end = c.boolean(sdoc["mission_end"], f"{key}.mission_end")
        if "interactive" in sdoc:
            svc.interactive = c.boolean(sdoc["interactive"], f"{key}.interactive")
        if "critical" in sdoc:
            svc.critical = c.boolean(sdoc["critical"], f"{key}.critical")
            if not svc.critical and svc.mission_end:
                c.fail(f"{key}.critical", "the mission_end service is always critical")
        svc.ready = readiness(c, sdoc.get("ready"), f"{key}.ready", svc.status_file)
        svc.restart = restart_policy(c, sdoc["restart"], f"{key}.restart", base_restart) \
            if "restart" in sdoc else RestartPolicy(base_restart.budget, base_restart.backoff_s,
                                                    base_restart.backoff_max_s,
                                                    base_restart.no_restart_exit_codes)
        if net.hosts:
            if "host" not in sdoc:
                c.fail(f"{key}.host", "missing (required when the launch file has hosts)")
            svc.host = c.string(sdoc["host"], f"{key}.host")
            if svc.host not in hosts:
                c.fail(f"{key}.host", f"'{svc.host}' is not one of hosts ({', '.join(hosts)})")
        elif "host" in sdoc:
            c.fail(f"{key}.host", "only with hosts (declare them at the top level)")
        if "enabled" in sdoc and not c.boolean(sdoc["enabled"], f"{key}.enabled"):
            continue  # left out; the others keep their positions (exit codes 10+i / 40+i)
        launch.services.append(svc)
    if sum(s.mission_end for s in launch.services) > 1:
        c.fail("services", "at most one service has mission_end: true")
    if net.discovery == "server":
        host = net.host(net.server_host)
        # fast-discovery-server is what `fastdds discovery` runs; called directly (stdbuf: its
        # banner reaches the log at once) it is one process that stops on SIGINT.
        launch.services.insert(0, Service(
            name=DISCOVERY_SERVICE, executable="stdbuf", index=0,
            args=["-oL", "fast-discovery-server", "-i", "0", "-l", host.address,
                  "-p", str(net.server_port)],
            host=host.name, status_file=False, restart=RestartPolicy(
                base_restart.budget, base_restart.backoff_s, base_restart.backoff_max_s, ()),
            ready=Readiness(log="Server is running", timeout_s=30.0)))
    return launch


def peek_name(path):
    """The launch's name (for the default run dir) before it is fully loaded."""
    try:
        with open(path, encoding="utf-8") as f:
            raw = yaml.safe_load(f)
    except OSError as e:
        raise LaunchError(f"{os.path.abspath(path)}: cannot read ({e.strerror})")
    except yaml.YAMLError as e:
        raise LaunchError(f"{os.path.abspath(path)}: not valid YAML: {e}")
    name = raw.get("name") if isinstance(raw, dict) else None
    if isinstance(name, str) and LAUNCH_NAME_RE.fullmatch(name):
        return name
    return os.path.splitext(os.path.basename(path))[0]
