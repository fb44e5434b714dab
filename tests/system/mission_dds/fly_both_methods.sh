#!/usr/bin/env bash
# System test: a sparse-forest mission through the five real services over DDS (lockstep),
# once with each method: the goal is reached with zero collisions, and the report is complete.
set -uo pipefail
root=$(cd "$(dirname "$0")/../../.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail=0; passed=0
for method in trust-aware trust-unaware; do
  out="$work/$method"
  ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-0} "$root/orchestration/trustfly" fly --no-build --forest sparse \
    --method "$method" --pilot synthetic:1 --seed 1 --out "$out" > "$work/$method.log" 2>&1
  rc=$?
  if [[ $rc -ne 0 || ! -f $out/metrics.json ]]; then
    echo "FAIL $method: fly exited $rc"; tail -30 "$work/$method.log"; fail=$((fail + 1)); continue
  fi
  verdict=$(/usr/bin/python3 - "$out" <<'PY'
import json, os, sys
d = sys.argv[1]
m = json.load(open(os.path.join(d, "metrics.json")))
problems = []
if m["reached_goal"] is not True: problems.append("goal not reached")
if m["collisions"] != 0: problems.append(f"{m['collisions']} collisions")
if not m["num_inputs"] > 0: problems.append("no operator inputs")
for f in ("timeline.csv", "forest.csv", "trajectory.png", "logs/sim.log", "logs/planner.log"):
    if not os.path.getsize(os.path.join(d, f)): problems.append(f"{f} empty")
print("; ".join(problems) if problems else f"ok: {m['duration_s']:.1f} s, {m['distance_m']:.1f} m, {m['num_inputs']} inputs")
PY
)
  if [[ $verdict == ok* ]]; then echo "PASS $method: $verdict"; passed=$((passed + 1));
  else echo "FAIL $method: $verdict"; tail -30 "$work/$method.log"; fail=$((fail + 1)); fi
done
echo "mission: $passed passed, $fail failed"
[[ $fail -eq 0 ]]
