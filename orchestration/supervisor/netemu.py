"""Where services run and how their DDS participants find each other.

LoopbackNetwork: one host. Services run here, DDS stays on loopback (ROS_LOCALHOST_ONLY=1 and
the project's localhost-only participant profile), exactly as every other project command.

EmulatedNetwork: the launch file's `hosts`, emulated on this machine, all made by the supervisor
and removed when it exits (`down` removes what a killed supervisor left, from supervisor.json):
  - per host a network namespace `tfs<tag>-<host>` with `lo` up and `eth0` (one end of a veth
    pair; the other end, `tfs<tag>b<i>`, is a port of the bridge `tfs<tag>br` in this
    namespace). The bridge has no address: nothing routes between the emulated hosts and this
    machine's real interfaces, so DDS traffic stays inside the namespaces.
  - per host its own /dev/shm: a folder /dev/shm/tfs<tag>-<host> bind-mounted over /dev/shm in
    the mount namespace `ip netns exec` gives every service. Services on one host share it (shared
    memory and data sharing between them keep working); across hosts there is none, so shared
    memory cannot bypass the emulated network.
  - discovery:
      multicast  route 224.0.0.0/4 on eth0; TRUSTFLY_DDS_NETWORK=multihost (the project's
                 "trustfly_multihost" participant profile: built-in UDPv4 + shared memory).
      peers      no multicast route; a generated participant profile per host: UDPv4 on the
                 host's address + shared memory, initial peers = every host's address.
      server     a generated CLIENT participant profile per host (same transports) whose
                 discovery server is fast-discovery-server on the launch file's server host.
    Generated profiles go into RUN_DIR/qos/profiles.xml: a copy of the project's profiles with
    the participant profiles "trustfly_host_<host>" added; services get
    TRUSTFLY_QOS_PROFILES=<that file> and TRUSTFLY_DDS_PARTICIPANT_PROFILE=trustfly_host_<host>.
"""
import ipaddress
import os
import shutil
import subprocess
import time
from xml.sax.saxutils import escape


class NetworkError(Exception):
    """The emulated hosts cannot be made (not root, no `ip netns`, a command failed)."""


DDS_ENV_KEYS = ("ROS_LOCALHOST_ONLY", "TRUSTFLY_DDS_NETWORK", "TRUSTFLY_DDS_PARTICIPANT_PROFILE",
                "ROS_DISCOVERY_SERVER", "FASTRTPS_DEFAULT_PROFILES_FILE")


class LoopbackNetwork:
    kind = "loopback"

    def __init__(self, qos_file):
        self.qos_file = qos_file

    def setup(self):
        pass

    def teardown(self):
        pass

    def wrap(self, host, argv):
        return argv

    def env(self, host, env):
        env.setdefault("ROS_LOCALHOST_ONLY", "1")
        env.setdefault("TRUSTFLY_QOS_PROFILES", self.qos_file)
        return env

    def describe(self):
        return {"kind": self.kind}


def netns_available():
    """None if network namespaces can be made here, else the reason."""
    if os.geteuid() != 0:
        return "emulated hosts need root (ip netns)"
    for tool in ("ip", "sh", "mount"):
        if shutil.which(tool) is None:
            return f"emulated hosts need '{tool}' (not found)"
    r = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True)
    if r.returncode != 0:
        return "ip netns does not work here: " + (r.stderr.strip() or f"exit {r.returncode}")
    return None


def run_ip(args, check=True):
    r = subprocess.run(["ip"] + args, capture_output=True, text=True)
    if check and r.returncode != 0:
        raise NetworkError(f"ip {' '.join(args)}: {r.stderr.strip() or 'exit %d' % r.returncode}")
    return r


def pick_tag():
    """Four hex digits from our pid; moved on while a bridge of that name exists."""
    n = os.getpid() & 0xFFFF
    for k in range(64):
        tag = f"{(n + k) & 0xFFFF:04x}"
        if run_ip(["link", "show", f"tfs{tag}br"], check=False).returncode != 0:
            return tag
    raise NetworkError("no free network tag (64 bridges tfs*br exist?)")


class EmulatedNetwork:
    kind = "emulated"

    def __init__(self, network, run_dir, qos_file):
        self.net = network
        self.run_dir = run_dir
        self.qos_file = qos_file
        self.tag = None
        self.hosts = {}      # name -> {"netns", "address", "bridge_port", "shm"}
        self.bridge = None
        self.generated_qos = None

    # -- lifetime --------------------------------------------------------------------------------
    def setup(self):
        reason = netns_available()
        if reason:
            raise NetworkError(reason)
        self.tag = pick_tag()
        prefix = ipaddress.IPv4Network(self.net.subnet).prefixlen
        self.bridge = f"tfs{self.tag}br"
        try:
            run_ip(["link", "add", self.bridge, "type", "bridge"])
            # No IGMP querier here: flood multicast instead of snooping it away.
            run_ip(["link", "set", self.bridge, "type", "bridge", "mcast_snooping", "0"],
                   check=False)
            run_ip(["link", "set", self.bridge, "up"])
            for i, h in enumerate(self.net.hosts):
                ns = f"tfs{self.tag}-{h.name}"
                port, inner = f"tfs{self.tag}b{i}", f"tfs{self.tag}n{i}"
                shm = f"/dev/shm/tfs{self.tag}-{h.name}"
                self.hosts[h.name] = {"netns": ns, "address": h.address, "bridge_port": port,
                                      "shm": shm}
                run_ip(["netns", "add", ns])
                run_ip(["link", "add", port, "type", "veth", "peer", "name", inner])
                run_ip(["link", "set", port, "master", self.bridge, "up"])
                run_ip(["link", "set", inner, "netns", ns])
                run_ip(["-n", ns, "link", "set", inner, "name", "eth0"])
                run_ip(["-n", ns, "addr", "add", f"{h.address}/{prefix}", "dev", "eth0"])
                run_ip(["-n", ns, "link", "set", "lo", "up"])
                run_ip(["-n", ns, "link", "set", "eth0", "up"])
                if self.net.discovery == "multicast":
                    run_ip(["-n", ns, "route", "add", "224.0.0.0/4", "dev", "eth0"])
                os.makedirs(shm, mode=0o1777, exist_ok=True)
                os.chmod(shm, 0o1777)
            if self.net.discovery in ("peers", "server"):
                self.generated_qos = os.path.join(self.run_dir, "qos", "profiles.xml")
                write_profiles(self.qos_file, self.generated_qos, self.net)
        except Exception:
            self.teardown()
            raise

    def teardown(self):
        teardown(self.describe())

    # -- per service -----------------------------------------------------------------------------
    def wrap(self, host, argv):
        h = self.hosts[host]
        # ip netns exec gives the command its own mount namespace (slave of ours): the bind mount
        # of the host's shm folder stays inside it. Both `ip` and `sh` exec, so the pid we get is
        # the service's.
        return ["ip", "netns", "exec", h["netns"], "sh", "-c",
                'mount --bind "$0" /dev/shm && exec "$@"', h["shm"]] + list(argv)

    def env(self, host, env):
        for k in DDS_ENV_KEYS:
            env.pop(k, None)
        if self.net.discovery == "multicast":
            env["TRUSTFLY_QOS_PROFILES"] = self.qos_file
            env["TRUSTFLY_DDS_NETWORK"] = "multihost"
        else:
            env["TRUSTFLY_QOS_PROFILES"] = self.generated_qos
            env["TRUSTFLY_DDS_PARTICIPANT_PROFILE"] = profile_name(host)
        return env

    def describe(self):
        return {"kind": self.kind, "discovery": self.net.discovery, "tag": self.tag,
                "bridge": self.bridge, "subnet": self.net.subnet, "hosts": self.hosts,
                "qos_profiles": self.generated_qos,
                "server": (f"{self.net.host(self.net.server_host).address}:{self.net.server_port}"
                           if self.net.discovery == "server" else None)}


def teardown(desc):
    """Removes what EmulatedNetwork.setup made (also from a dead supervisor's supervisor.json):
    kills what still runs in the namespaces, deletes them (their veth ends go with them), the
    bridge and the shm folders. Errors are ignored: it must always get as far as it can."""
    if not desc or desc.get("kind") != "emulated":
        return
    hosts = desc.get("hosts") or {}
    for h in hosts.values():
        r = run_ip(["netns", "pids", h["netns"]], check=False)
        for pid in r.stdout.split():
            try:
                os.kill(int(pid), 9)
            except (OSError, ValueError):
                pass
    if hosts:
        time.sleep(0.1)
    for h in hosts.values():
        run_ip(["netns", "del", h["netns"]], check=False)
        run_ip(["link", "del", h["bridge_port"]], check=False)
        shm = h.get("shm", "")
        if shm.startswith("/dev/shm/tfs"):
            shutil.rmtree(shm, ignore_errors=True)
    if desc.get("bridge"):
        run_ip(["link", "del", desc["bridge"]], check=False)


# ---- generated participant profiles -------------------------------------------------------------
def profile_name(host):
    return f"trustfly_host_{host}"


def udp_locator(address, port=None):
    p = f"<port>{port}</port>" if port is not None else ""
    return f"<locator><udpv4><address>{escape(address)}</address>{p}</udpv4></locator>"


def host_profiles(net):
    """(transport descriptors, participant profiles) XML for every host of `net`."""
    transports, participants = [], []
    for h in net.hosts:
        tid = f"trustfly_udp_host_{h.name}"
        transports.append(f"""
      <transport_descriptor>
        <transport_id>{tid}</transport_id>
        <type>UDPv4</type>
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <interfaceWhiteList><address>{h.address}</address></interfaceWhiteList>
      </transport_descriptor>""")
        if net.discovery == "peers":
            peers = "".join(f"\n              {udp_locator(o.address)}" for o in net.hosts)
            builtin = f"""
          <initialPeersList>{peers}
          </initialPeersList>"""
        else:
            server = net.host(net.server_host)
            builtin = f"""
          <discovery_config>
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <discoveryServersList>
              <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                <metatrafficUnicastLocatorList>
                  {udp_locator(server.address, net.server_port)}
                </metatrafficUnicastLocatorList>
              </RemoteServer>
            </discoveryServersList>
          </discovery_config>"""
        participants.append(f"""
    <!-- generated by the supervisor: host {h.name} ({h.address}), discovery {net.discovery} -->
    <participant profile_name="{profile_name(h.name)}">
      <rtps>
        <name>trustfly</name>
        <builtin>{builtin}
        </builtin>
        <userTransports>
          <transport_id>trustfly_shm</transport_id>
          <transport_id>{tid}</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>""")
    return "".join(transports), "".join(participants)


def write_profiles(project_file, out_file, net):
    """Copy of the project's profiles with the hosts' participant profiles added."""
    with open(project_file, encoding="utf-8") as f:
        text = f.read()
    for tag in ("</transport_descriptors>", "</profiles>"):
        if text.count(tag) != 1:
            raise NetworkError(f"{project_file}: expected one {tag}, found {text.count(tag)}")
    transports, participants = host_profiles(net)
    text = text.replace("</transport_descriptors>", transports + "\n    </transport_descriptors>")
    text = text.replace("</profiles>", participants + "\n  </profiles>")
    os.makedirs(os.path.dirname(out_file), exist_ok=True)
    tmp = out_file + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, out_file)
