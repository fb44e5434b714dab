# One mission through the five services on this machine, DDS on loopback: what
# `orchestration/trustfly fly` runs (it sets the params from its flags).
#   orchestration/trustfly up orchestration/launch/mission.yaml --set forest=sparse
# Report (metrics.json, timeline.csv, map.bt) in ${report}; logs in RUN_DIR/logs.
name: mission
params:
  forest: dense            # sparse | medium | dense
  method: trust-aware      # trust-aware | trust-unaware
  pilot: synthetic:1       # the operator's --pilot: synthetic:N, keyboard or ros2 (fly --pilot web: ros2)
  pilot_number: 1          # recorded in metrics.json (N of synthetic:N; 0 for keyboard / ros2)
  seed: 1
  speed: lockstep          # lockstep | realtime | N (x real time)
  lockstep_flag: [--lockstep]   # [] unless speed is lockstep
  sim_timeout_s: 300       # mission timeout, sim seconds
  wall_timeout_s: 6120     # the whole run, wall-clock seconds (fly: 20 x sim_timeout_s + 120)
  report: ${run_dir}/report
  bridge: false            # trustfly-bridge (Foxglove WebSocket) beside the mission
  bridge_port: 8765        # its first port tried; the next free one up to +20 when taken
  bridge_publish_flag: []  # [--no-client-publish]: clients cannot publish /cmd_vel
  bridge_station_flags: [] # [--station-info, FILE]: the pilot station's /station.json
  record: false            # trustfly-record: ${report}/mission.mcap (+ metadata.yaml, rosbag2)
timeout_s: ${wall_timeout_s}
restart: {budget: 3, backoff_s: 0.5, backoff_max_s: 8}
services:
  - name: perception
    executable: ${build}/services/perception/node/trustfly-perception
    args: [--root, "${root}", "${lockstep_flag}", --octomap, "${report}/map.bt"]
  - name: trust
    executable: ${build}/services/trust/node/trustfly-trust
    args: [--root, "${root}", "${lockstep_flag}"]
    ready:
      matched: [sub rt/trustfly/local_esdf]
  - name: planner
    executable: ${build}/services/planner/node/trustfly-planner
    args: [--root, "${root}", "${lockstep_flag}", --method, "${method}"]
    ready:
      matched: [sub rt/trustfly/local_esdf, sub rt/trustfly/trust_state]
  - name: operator
    executable: ${build}/services/operator/node/trustfly-operator
    args: [--root, "${root}", "${lockstep_flag}", --pilot, "${pilot}", --seed, "${seed}"]
    ready:
      matched: [pub rt/trustfly/operator_input]
  - name: bridge           # not mission-critical: restarted when it crashes, the mission
    enabled: ${bridge}     # flies on without it when it cannot run
    critical: false
    executable: ${build}/services/bridge/node/trustfly-bridge
    args: [--port, "${bridge_port}", "${bridge_publish_flag}", "${bridge_station_flags}"]
    restart: {budget: 10, backoff_s: 0.5, backoff_max_s: 4}
  - name: record           # not mission-critical either: a recording is not worth a flight
    enabled: ${record}
    critical: false
    executable: ${build}/services/bridge/node/trustfly-record
    args: [--out, "${report}"]
    restart: false         # a restart would begin a new file over the first one
  - name: sim
    executable: ${build}/services/sim/node/trustfly-sim
    # trust, planner and operator read VehicleState (perception reads clouds only)
    args: [--root, "${root}", --forest, "${forest}", --seed, "${seed}", --speed, "${speed}",
           --out, "${report}", --method, "${method}", --pilot, "${pilot_number}",
           --timeout-s, "${sim_timeout_s}", --wait-subscribers, "3"]
    mission_end: true      # its exit with 0 is the end of the mission
    restart: false         # a restarted sim would be a new flight
