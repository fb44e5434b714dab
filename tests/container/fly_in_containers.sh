#!/usr/bin/env bash
# Container test (SPEC 6): the five services in podman containers on two simulated hosts.
#   fly_in_containers.sh BUILD_DIR
# GIVEN the service image built from BUILD_DIR (orchestration/containers/build_images.sh) and two
#       network namespaces made here, "vehicle" and "ground", joined by a bridge (a third
#       namespace), nothing else: no route out, so no packet can leave them;
# WHEN  sim, perception, trust and planner run in containers on the vehicle (one network
#       namespace and one private /dev/shm, so the 2 MiB ESDF and the clouds keep using data
#       sharing) and the operator runs on the ground (its VehicleState, ForestWorld and
#       OperatorInput cross the bridge over UDP, multicast discovery), flying a sparse mission
#       in lockstep;
# THEN  the sim finishes with the goal reached, zero collisions and operator inputs received
#       (so ground -> vehicle worked), and every service stops cleanly (exit 0) on SIGTERM.
# Namespaces, containers, the image and the shared-memory folder are removed on exit, whatever
# happens. Needs root, podman, runc and iproute2 (orchestration/trustfly setup installs them);
# exits 77 (skipped) without them. TRUSTFLY_CONTAINER_TEST_KEEP=DIR keeps the services' logs and
# the mission report in DIR.
set -uo pipefail
build_dir=${1:?usage: fly_in_containers.sh BUILD_DIR}
root=$(cd "$(dirname "$0")/../.." && pwd)
skip() { echo "SKIP: $*"; exit 77; }
[[ $(id -u) -eq 0 ]] || skip "needs root (rootful podman, network namespaces)"
for tool in podman runc ip /usr/bin/python3; do
  command -v "$tool" >/dev/null || skip "$tool missing (orchestration/trustfly setup installs it)"
done
export CONTAINERS_CONF=${CONTAINERS_CONF:-$root/orchestration/containers/containers.conf}
domain=${ROS_DOMAIN_ID:-0}

tag="tfc$$"
image="localhost/trustfly-test:$tag"
net="${tag}n"; vehicle="${tag}v"; ground="${tag}g"
work=$(mktemp -d "${TMPDIR:-/tmp}/trustfly-container-test.XXXXXX")
shm="/dev/shm/trustfly-$tag-vehicle"  # the vehicle's own /dev/shm (a folder of the host's tmpfs)
services=(perception trust planner operator sim)
t0=$(date +%s)

cleanup() {
  if [[ -n ${TRUSTFLY_CONTAINER_TEST_KEEP:-} ]]; then
    mkdir -p "$TRUSTFLY_CONTAINER_TEST_KEEP/logs"
    cp -R "$work/out/." "$TRUSTFLY_CONTAINER_TEST_KEEP/" 2>/dev/null
    for svc in "${services[@]}"; do
      podman logs "$tag-$svc" > "$TRUSTFLY_CONTAINER_TEST_KEEP/logs/$svc.log" 2>&1
    done
  fi
  for svc in "${services[@]}"; do podman rm -f -t 0 "$tag-$svc" >/dev/null 2>&1; done
  podman rmi -f "$image" >/dev/null 2>&1
  for ns in "$vehicle" "$ground" "$net"; do
    ip netns pids "$ns" 2>/dev/null | xargs -r kill -9 2>/dev/null
    ip netns del "$ns" 2>/dev/null
  done
  rm -rf "$work" "$shm"
}
trap cleanup EXIT
# Leftovers of a run that was killed (SIGKILL skips the trap): names carry the dead test's pid.
for ns in $(ip netns list 2>/dev/null | awk '{print $1}' | grep -E '^tfc[0-9]+[nvg]$'); do
  old=${ns:3:-1}
  kill -0 "$old" 2>/dev/null && continue
  for svc in "${services[@]}"; do podman rm -f -t 0 "tfc$old-$svc" >/dev/null 2>&1; done
  podman rmi -f "localhost/trustfly-test:tfc$old" >/dev/null 2>&1
  ip netns del "$ns" 2>/dev/null
  rm -rf "/dev/shm/trustfly-tfc$old-vehicle"
done
trap 'exit 130' INT TERM
fail() {
  echo "FAIL: $*"
  for svc in "${services[@]}"; do
    podman container exists "$tag-$svc" || continue
    echo "--- $svc (last lines)"; podman logs "$tag-$svc" 2>&1 | tail -15
  done
  exit 1
}
elapsed() { echo $(( $(date +%s) - t0 )); }

# ---- image ---------------------------------------------------------------------------------------
"$root/orchestration/containers/build_images.sh" "$build_dir" --tag "$image" ||
  fail "image build failed"
echo "image $image built after $(elapsed) s"

# ---- two hosts on a bridge -------------------------------------------------------------------------
# Test-only addresses (198.18.0.0/15, RFC 2544) inside namespaces of our own; no default route.
must() { "$@" || fail "$*"; }
must ip netns add "$net"
must ip netns add "$vehicle"
must ip netns add "$ground"
must ip -n "$net" link add br0 type bridge mcast_snooping 0
must ip -n "$net" link set br0 up
i=1
for ns in "$vehicle" "$ground"; do
  must ip link add "${ns}0" type veth peer name "${ns}1"
  must ip link set "${ns}0" netns "$ns"
  must ip -n "$ns" link set "${ns}0" name eth0
  must ip link set "${ns}1" netns "$net"
  must ip -n "$net" link set "${ns}1" master br0 up
  must ip -n "$ns" addr add "198.18.1.$i/24" dev eth0
  must ip -n "$ns" link set lo up
  must ip -n "$ns" link set eth0 up multicast on
  must ip -n "$ns" route add 224.0.0.0/4 dev eth0  # DDS discovery multicast goes over the bridge
  i=$((i + 1))
done
mkdir -p "$shm" "$work/out"

# ---- services ----------------------------------------------------------------------------------------
# Multi-host mode: built-in UDP (multicast discovery on the namespace's interfaces) + shared memory.
run_service() {  # run_service NAME NAMESPACE [podman options...] -- COMMAND...
  local name=$1 ns=$2; shift 2
  local opts=()
  while [[ $1 != -- ]]; do opts+=("$1"); shift; done
  shift
  podman run -d --pull=never --name "$tag-$name" --hostname "${ns: -1}-$name" \
    --network "ns:/run/netns/$ns" \
    -e ROS_LOCALHOST_ONLY=0 -e TRUSTFLY_DDS_NETWORK=multihost -e ROS_DOMAIN_ID="$domain" \
    "${opts[@]}" "$image" "$@" >/dev/null || fail "podman run $name failed"
  local deadline=$(( $(date +%s) + 90 ))
  until podman logs "$tag-$name" 2>&1 | grep -q "trustfly-$name: ready"; do
    [[ $(podman inspect -f '{{.State.Running}}' "$tag-$name" 2>/dev/null) == true ]] ||
      fail "trustfly-$name exited before it was ready"
    (( $(date +%s) < deadline )) || fail "trustfly-$name not ready within 90 s"
    sleep 0.2
  done
  echo "trustfly-$name ready on $([[ $ns == "$vehicle" ]] && echo vehicle || echo ground) after $(elapsed) s"
}
on_vehicle=(-v "$shm:/dev/shm")
cfg=/opt/trustfly
run_service perception "$vehicle" "${on_vehicle[@]}" -v "$work/out:/out" -- \
  trustfly-perception --root $cfg --lockstep --octomap /out/map.bt
run_service trust "$vehicle" "${on_vehicle[@]}" -- trustfly-trust --root $cfg --lockstep
run_service planner "$vehicle" "${on_vehicle[@]}" -- \
  trustfly-planner --root $cfg --config $cfg/services/planner/config/planner.yaml \
  --method trust-aware --lockstep
run_service operator "$ground" -- \
  trustfly-operator --root $cfg --config $cfg/services/operator/config/operator.yaml \
  --pilot synthetic:1 --seed 1 --lockstep
run_service sim "$vehicle" "${on_vehicle[@]}" -v "$work/out:/out" -- \
  trustfly-sim --root $cfg --forest sparse --seed 1 --speed lockstep --method trust-aware \
  --pilot 1 --timeout-s 150 --wait-subscribers 3 --out /out

# The vehicle's services share one /dev/shm: the bulk writers' data-sharing pools are there.
compgen -G "$shm/fast_datasharing_*" >/dev/null ||
  fail "no data-sharing segment in the vehicle's /dev/shm (is it mounted into the containers?)"
echo "vehicle /dev/shm: $(compgen -G "$shm/fast_datasharing_*" | wc -l) data-sharing segments"

# ---- the mission -------------------------------------------------------------------------------------
sim_rc=$(timeout 600 podman wait "$tag-sim") || fail "the mission did not finish within 600 s"
echo "mission finished after $(elapsed) s (sim exit $sim_rc)"
[[ $sim_rc == 0 ]] || fail "trustfly-sim exited with $sim_rc"
for svc in perception trust planner operator; do
  podman stop -t 20 "$tag-$svc" >/dev/null 2>&1
  rc=$(podman inspect -f '{{.State.ExitCode}}' "$tag-$svc")
  [[ $rc == 0 ]] || fail "trustfly-$svc exited with $rc on SIGTERM"
done
read -r ground_rx ground_tx < <(ip -n "$ground" -s -j link show eth0 | /usr/bin/python3 -c \
  'import json,sys; s=json.load(sys.stdin)[0]["stats64"]; print(s["rx"]["bytes"], s["tx"]["bytes"])')
echo "bridge traffic of the ground host: received $((ground_rx / 1024)) KiB, sent $((ground_tx / 1024)) KiB"

verdict=$(/usr/bin/python3 - "$work/out" <<'PY'
import json, os, sys
d = sys.argv[1]
try:
    m = json.load(open(os.path.join(d, "metrics.json")))
except (OSError, ValueError) as e:
    print(f"no metrics.json: {e}"); sys.exit()
problems = []
if m.get("reached_goal") is not True: problems.append("goal not reached")
if m.get("collisions") != 0: problems.append(f"{m.get('collisions')} collisions")
if not m.get("num_inputs", 0) > 0: problems.append("no operator inputs reached the vehicle")
for f in ("timeline.csv", "map.bt"):
    p = os.path.join(d, f)
    if not os.path.exists(p) or not os.path.getsize(p): problems.append(f"{f} missing or empty")
print("; ".join(problems) if problems else
      f"ok: goal reached, 0 collisions, {m['duration_s']:.1f} s, {m['distance_m']:.1f} m, "
      f"{m['num_inputs']} operator inputs")
PY
)
[[ $verdict == ok* ]] || fail "$verdict"
echo "PASS: $verdict; wall time $(elapsed) s"
