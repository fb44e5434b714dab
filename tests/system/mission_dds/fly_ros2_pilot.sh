#!/usr/bin/env bash
# System test: a live sparse-forest mission through the five real services, flown by a
# ROS 2 stand-in on Cyclone DDS (the DDS under rmw_cyclonedds_cpp). `fly --pilot ros2` makes
# trustfly-operator take geometry_msgs/Twist on /cmd_vel; trustfly_cyclone_peer
# (tests/integration/cyclone_dds) publishes rt/cmd_vel with a constant forward speed and
# subscribes rt/trustfly/odom, rt/clock, rt/tf and rt/trustfly/planner_status. The mission is cut
# at --timeout-s of sim time: we assert progress, not the goal. Real time, as a ROS 2 pilot flies
# (lockstep would also work, but on a loaded machine the planner's occasional 10 s wait for a lost
# LocalEsdf stalls /clock and makes the run minutes long).
#
#   fly_ros2_pilot.sh PEER_EXE [DOMAIN]       (ctest: system.ros2_pilot_mission)
#
# TRUSTFLY_BUILD_DIR picks the build tree whose services fly (ctest sets it to its own). Checks:
#   - the peer got finite, plausible odometry inside the forest volume (x in [0, 70], |y| <= 10,
#     z in [0, 3]), a monotonic /clock covering the mission, and tf map->base_link equal to the
#     odometry of the same stamp;
#   - the planner planned with the peer's command: PlannerStatus.command_forward_velocity_mps
#     echoes the commanded speed; metrics.json counts operator inputs and the vehicle moved +x.
set -uo pipefail
root=$(cd "$(dirname "$0")/../../.." && pwd)
peer_exe=${1:?usage: fly_ros2_pilot.sh PEER_EXE [DOMAIN]}
domain=${2:-${ROS_DOMAIN_ID:-0}}
forward_mps=1.5     # exact in binary: the echo is compared with ==
mission_s=15        # sim seconds (the whole crossing would take ~50 s at this speed)
work=$(mktemp -d)
peer_pid=""
cleanup() {
  if [[ -n $peer_pid ]] && kill -0 "$peer_pid" 2>/dev/null; then kill "$peer_pid"; fi
  if [[ ${keep:-0} -eq 0 ]]; then rm -rf "$work"; else echo "kept $work"; fi
}
trap cleanup EXIT

# DDS on loopback only (PLATFORM.md): the Fast DDS services by ROS_LOCALHOST_ONLY + the project's
# profiles, the Cyclone peer by an explicit loopback configuration (whatever the caller exported).
export ROS_LOCALHOST_ONLY=1 ROS_DOMAIN_ID=$domain
export TRUSTFLY_QOS_PROFILES=${TRUSTFLY_QOS_PROFILES:-$root/orchestration/qos/profiles.xml}
export CYCLONEDDS_URI='<CycloneDDS><Domain id="any"><General><Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><Peers><Peer address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>'

t0=$SECONDS
# The pilot first (it waits for the operator's /cmd_vel reader); it ends 5 s after /clock stops.
"$peer_exe" --domain "$domain" --forward "$forward_mps" --planner-status --idle-exit 5 \
  --samples 100 --timeout 150 > "$work/peer.txt" 2> "$work/peer.err" &
peer_pid=$!
timeout 150 "$root/orchestration/trustfly" fly --no-build --forest sparse --method trust-aware \
  --pilot ros2 --seed 1 --speed realtime --timeout-s "$mission_s" --domain "$domain" \
  --out "$work/mission" > "$work/fly.log" 2>&1
fly_rc=$?
# The peer ends by itself 5 s after /clock stops; give it 20 s, then SIGTERM (it still prints
# its summary). A failed mission stops it at once.
waits=200; [[ $fly_rc -ne 0 ]] && waits=0
for _ in $(seq 1 $waits); do
  if ! kill -0 "$peer_pid" 2>/dev/null; then break; fi
  sleep 0.1
done
if kill -0 "$peer_pid" 2>/dev/null; then
  [[ $fly_rc -eq 0 ]] && echo "note: the Cyclone peer did not end by itself after the mission"
  kill -TERM "$peer_pid"
fi
wait "$peer_pid"; peer_rc=$?
peer_pid=""

verdict=$(/usr/bin/python3 - "$work" "$fly_rc" "$peer_rc" "$forward_mps" "$mission_s" <<'PY'
import json, math, os, sys
work, fly_rc, peer_rc, forward, mission_s = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), \
    float(sys.argv[4]), float(sys.argv[5])
problems = []
peer = {}
for line in open(os.path.join(work, "peer.txt")):
    key, _, rest = line.strip().partition(" ")
    peer[key] = rest
def nums(key):
    return [float(v) for v in peer.get(key, "").split()]
def fields(key):
    return dict(kv.split("=", 1) for kv in peer.get(key, "").split() if "=" in kv)
if fly_rc != 0: problems.append(f"fly exited {fly_rc}")
if peer_rc != 0: problems.append(f"peer exited {peer_rc}")
if "implausible" in peer: problems.append("peer: implausible " + peer["implausible"])
rec = fields("received")
for k in ("odom", "clock", "tf"):
    if int(rec.get(k, 0)) < 100: problems.append(f"peer received only {rec.get(k, 0)} {k}")
if int(rec.get("cmd_vel", 0)) < 20: problems.append(f"peer sent only {rec.get('cmd_vel', 0)} cmd_vel")
r = nums("odom_range")  # xmin xmax ymin ymax zmin zmax
if len(r) != 6 or not all(map(math.isfinite, r)):
    problems.append("no odometry range")
elif not (0 <= r[0] and r[1] <= 70 and -10 <= r[2] and r[3] <= 10 and 0 <= r[4] and r[5] <= 3):
    problems.append(f"odometry outside the forest volume: {r}")
first, last = nums("first_odom"), nums("last_odom")
progress = last[1] - first[1] if first and last else float("nan")
if not progress >= 5.0: problems.append(f"vehicle moved {progress:.2f} m in +x (want >= 5)")
c = nums("clock")  # first last
if len(c) != 2 or not (0 <= c[0] <= 1.0 and c[1] >= 0.8 * mission_s and c[1] <= mission_s + 0.5):
    problems.append(f"clock span {c} does not cover the {mission_s:.0f} s mission")
tf = fields("tf_vs_odom")
if int(tf.get("matched", 0)) < 100 or float(tf.get("max_translation_m", 1)) > 1e-9 or \
        float(tf.get("max_rotation", 1)) > 1e-9:
    problems.append(f"tf map->base_link does not match odom: {peer.get('tf_vs_odom')}")
ps = fields("planner_status")
if int(ps.get("echo", 0)) < 20 or float(ps.get("last_forward", "nan")) != forward:
    problems.append(f"planner did not echo the commanded {forward} m/s: {peer.get('planner_status')}")
try:
    m = json.load(open(os.path.join(work, "mission", "metrics.json")))
    if not m["num_inputs"] > 0: problems.append("metrics: no operator inputs")
    if not m["distance_m"] >= 5.0: problems.append(f"metrics: distance {m['distance_m']:.2f} m")
    summary = (f"{m['duration_s']:.1f} s sim, {m['distance_m']:.1f} m, {m['num_inputs']} inputs, "
               f"{m['collisions']} collisions")
except (OSError, KeyError, ValueError) as e:
    problems.append(f"metrics.json: {e}")
    summary = ""
print("; ".join(problems) if problems else
      f"ok: {summary}; peer odom={rec['odom']} clock={rec['clock']} tf={rec['tf']} "
      f"cmd_vel={rec['cmd_vel']}, +x {progress:.1f} m, planner echoes {ps['echo']}/{ps['n']}")
PY
)
if [[ $verdict == ok* ]]; then
  echo "PASS ros2 pilot mission ($((SECONDS - t0)) s wall): $verdict"
  exit 0
fi
echo "FAIL ros2 pilot mission: $verdict"
echo "--- peer"; cat "$work/peer.txt" "$work/peer.err"
echo "--- fly"; tail -30 "$work/fly.log"
keep=1
exit 1
