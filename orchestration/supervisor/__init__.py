"""trustfly supervisor: runs the services of a launch file (SPEC section 6).

    orchestration/trustfly up LAUNCH.yaml [--run-dir DIR] [--detach] [--set KEY=VALUE ...]
                                          [--domain N]
    orchestration/trustfly status [--run-dir DIR] [--json]
    orchestration/trustfly down [--run-dir DIR]

`up` starts the services in the launch file's order, each once the previous one is ready
(its status file says "ready" and the endpoints under `ready.matched` have their matches),
restarts a crashed service (non-zero exit or a signal) after an exponential back-off while its
restart budget lasts, and returns when the service marked `mission_end` exits with 0, on
SIGINT/SIGTERM (SIGINT to every service, SIGKILL after `grace_s`; a second signal kills at once),
or when something fails for good. `fly` runs orchestration/launch/mission.yaml through it.

DDS domain: every run holds the lock of its domain (domains.py: an flock'ed
/tmp/trustfly-domains/domain-<N>.lock naming the mission, or TRUSTFLY_DOMAIN_LOCK_DIR) from
before its first service starts until its last one has stopped. A domain held by another
running mission (its lock, or trustfly services of a run dir running with that ROS_DOMAIN_ID)
is refused with exit code 2 and a message naming that mission. `fly` and `experiment
--distributed` pick a free domain when none is given (domains.AUTO_DOMAINS).

Run dir (default out/run-<launch name>; the services' working directory):
  supervisor.pid          the supervisor's pid (removed when it ends)
  supervisor.json         {"launch", "state", "pid", "domain_id", "domain_source",
                           "domain_lock", "exit_code", "reason",
                           "network", "services": {NAME: {"pid", "state", "restarts",
                           "restart_budget", "exit_codes", "host", "started_at", "log",
                           "status_file", "command", ...}}}; rewritten atomically on every change
                          and once a second. Supervisor state: starting | running | stopping |
                          completed | stopped | failed. Service state: waiting | starting | ready |
                          restarting | failed | stopped. exit_codes: one per ended incarnation,
                          negative = killed by that signal (-9: SIGKILL).
  logs/<service>.log      stdout+stderr of every incarnation, appended, one "==== supervisor:"
                          line before each
  status/<service>.json   the service's own status file (--status-file, --status-period-s)
  supervisor.log          the supervisor's own output with --detach
  qos/profiles.xml        generated participant profiles (emulated hosts, peers / server)

Exit codes of `up`:
  0        the mission ended: the `mission_end` service exited with 0
  1        internal error of the supervisor (a bug; services are stopped anyway)
  2        bad command line or launch file (the message names the key), an executable
           that does not exist, or a DDS domain held by another running mission
  3        the emulated hosts cannot be made (not root, no `ip netns`, a command failed)
  4        the launch file's `timeout_s` (wall clock) passed
  5        another supervisor runs in this run dir
  10 + i   critical service i (its position in `services`, counting from 0; the discovery server of
           `discovery: server` is 0 and shifts the others by one) failed for good: it crashed
           with its restart budget spent, exited with a code in its `no_restart_exit_codes`
           (default [2]: a config error is not retried), or could not be started
  40 + i   critical service i did not become ready within `ready.timeout_s` (or exited with 0 first)
  130/143  stopped by SIGINT / SIGTERM (`down` sends SIGTERM)
`status`: 0 the supervisor runs and every service is ready; 1 anything else; 2 no run dir /
no supervisor.json. `down`: 0 nothing runs any more; 1 something could not be stopped; 2 no
run dir.

Launch file (YAML; unknown keys, missing keys and bad types are errors naming the key):
  name: mission                  # [a-z][a-z0-9_-]*, default: the file name
  description: text
  params: {forest: dense, lockstep_flag: [--lockstep]}  # defaults; `up --set forest=sparse`
  domain_id: 0                   # optional: default ROS_DOMAIN_ID, else 0 (`up --domain` wins);
                                 # locked for the run (refused while another mission holds it)
  status_period_s: 0.25          # passed to every service as --status-period-s
  grace_s: 10                    # SIGINT -> SIGKILL
  timeout_s: 600                 # optional wall-clock limit of the run (exit 4)
  restart: {budget: 3, backoff_s: 0.5, backoff_max_s: 8, no_restart_exit_codes: [2]}
  hosts: {vehicle: {}, ground: {address: 10.77.0.20}}   # optional: emulated hosts (netns)
  network:                       # only with hosts
    discovery: multicast | peers | server
    subnet: 10.77.0.0/24         # hosts get .10, .11, ... unless they name an address
    server: {host: ground, port: 11811}                 # discovery: server only
  services:                      # started in this order
    - name: planner
      executable: ${build}/services/planner/node/trustfly-planner   # or a name on PATH
      args: [--root, "${root}", "${lockstep_flag}", --method, "${method}"]
      config: path               # passed as --config PATH
      env: {KEY: value}
      host: vehicle              # required with hosts, forbidden without
      ready:
        matched: ["sub rt/trustfly/local_esdf"]   # or {"pub rt/trustfly/vehicle_state": 3}
        log: "text"              # the incarnation's log must contain it
        timeout_s: 60
      restart: {budget: 5}       # overrides the top-level policy; `restart: false` = never
      status_file: true          # false: no --status-file (readiness = `ready.log` / alive)
      mission_end: false         # true: its exit with 0 ends the run (exit 0)
      interactive: false         # true: keeps the terminal (stdin/stdout), log gets stderr
      critical: true             # false: a service the mission does not need (the bridge, the
                                 # recorder): restarted like any other, but when it fails for
                                 # good or is not ready in time the run goes on without it
      enabled: true              # false: left out of this run (e.g. `enabled: ${bridge}`);
                                 # the others keep their positions for the exit codes
Variables: ${run_dir}, ${root} (the repository), ${build} (TRUSTFLY_BUILD_DIR or build/),
${launch_dir} and every parameter; `$$` is a `$`. A value that is exactly `${x}` takes x's type;
a list parameter standing alone in a list is spliced into it (zero or more arguments).

Network: one host = loopback only (ROS_LOCALHOST_ONLY=1, the localhost participant profile).
`hosts` = network namespaces the supervisor makes and removes (netemu.py says how).
Everything here is Python 3 standard library plus python3-yaml.
"""
