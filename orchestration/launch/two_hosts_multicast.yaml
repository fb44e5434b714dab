# The mission of mission.yaml on two emulated hosts (network namespaces the supervisor makes and
# removes; needs root): the vehicle (sim, perception, trust, planner) and the ground station
# (operator). Each host has its own /dev/shm, so the operator's traffic crosses the emulated
# network while data sharing keeps working inside the vehicle.
# Discovery: multicast (SPDP on 239.255.0.1; the supervisor routes 224.0.0.0/4 on each host's
# eth0; the services use the project's trustfly_multihost participant profile).
#   orchestration/trustfly up orchestration/launch/two_hosts_multicast.yaml --set forest=sparse
name: two_hosts_multicast
hosts:
  vehicle: {}
  ground: {}
network:
  discovery: multicast
params:
  forest: dense            # sparse | medium | dense
  method: trust-aware      # trust-aware | trust-unaware
  pilot: synthetic:1       # the operator's --pilot: synthetic:N, keyboard or ros2
  pilot_number: 1          # recorded in metrics.json (N of synthetic:N; 0 for keyboard / ros2)
  seed: 1
  speed: lockstep          # lockstep | realtime | N (x real time)
  lockstep_flag: [--lockstep]   # [] unless speed is lockstep
  sim_timeout_s: 300       # mission timeout, sim seconds
  wall_timeout_s: 6120     # the whole run, wall-clock seconds (fly: 20 x sim_timeout_s + 120)
  report: ${run_dir}/report
timeout_s: ${wall_timeout_s}
restart: {budget: 3, backoff_s: 0.5, backoff_max_s: 8}
services:
  - name: perception
    host: vehicle
    executable: ${build}/services/perception/node/trustfly-perception
    args: [--root, "${root}", "${lockstep_flag}", --octomap, "${report}/map.bt"]
  - name: trust
    host: vehicle
    executable: ${build}/services/trust/node/trustfly-trust
    args: [--root, "${root}", "${lockstep_flag}"]
    ready:
      matched: [sub rt/trustfly/local_esdf]
  - name: planner
    host: vehicle
    executable: ${build}/services/planner/node/trustfly-planner
    args: [--root, "${root}", "${lockstep_flag}", --method, "${method}"]
    ready:
      matched: [sub rt/trustfly/local_esdf, sub rt/trustfly/trust_state]
  - name: operator
    host: ground
    executable: ${build}/services/operator/node/trustfly-operator
    args: [--root, "${root}", "${lockstep_flag}", --pilot, "${pilot}", --seed, "${seed}"]
    ready:
      matched: [pub rt/trustfly/operator_input]
  - name: sim
    host: vehicle
    executable: ${build}/services/sim/node/trustfly-sim
    # trust, planner and operator read VehicleState (perception reads clouds only)
    args: [--root, "${root}", --forest, "${forest}", --seed, "${seed}", --speed, "${speed}",
           --out, "${report}", --method, "${method}", --pilot, "${pilot_number}",
           --timeout-s, "${sim_timeout_s}", --wait-subscribers, "3"]
    mission_end: true      # its exit with 0 is the end of the mission
    restart: false         # a restarted sim would be a new flight
