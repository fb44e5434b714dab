#!/usr/bin/env bash
# System test: a sparse-forest mission through the five real services over DDS (lockstep),
# once with each method: the goal is reached with zero collisions, and the report is complete.
# With --compare-batch (on in ctest), also the same flight in batch mode (trustfly-mission, every
# core in one process), which must agree with the distributed one EXACTLY (tolerance 0): every
# metric and every timeline value, except what is wall time (planner cycle times) or private to
# the synthetic pilot (its internal trust, which no message carries). The batch loop runs the same
# stages in the same order on the values the wire delivers (docs/loop.md, "Batch and
# distributed"), so any difference is a bug; the first differing timeline row is printed.
#   usage: fly_both_methods.sh [BUILD_DIR] [--compare-batch]   (default: the repository's build/)
set -uo pipefail
root=$(cd "$(dirname "$0")/../../.." && pwd)
build=${1:-${TRUSTFLY_BUILD_DIR:-$root/build}}
compare_batch=0; [[ ${2:-} == --compare-batch ]] && compare_batch=1
export TRUSTFLY_BUILD_DIR=$build
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail=0; passed=0
for method in trust-aware trust-unaware; do
  out="$work/$method"
  # the caller's ROS_DOMAIN_ID if set, else fly picks a free domain
  "$root/orchestration/trustfly" fly --no-build --forest sparse \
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

  [[ $compare_batch -eq 1 ]] || continue
  batch="$work/$method-batch"
  if ! "$build/services/mission/trustfly-mission" --forest sparse --method "$method" --pilot 1 \
       --seed 1 --out "$batch" --quiet > "$work/$method-batch.log" 2>&1; then
    echo "FAIL $method: batch flight failed"; tail -20 "$work/$method-batch.log"; fail=$((fail + 1)); continue
  fi
  agree=$(/usr/bin/python3 "$root/tests/system/mission_dds/compare_flights.py" "$out" "$batch")
  if [[ $agree == ok* ]]; then echo "PASS $method distributed = batch: $agree"; passed=$((passed + 1));
  else echo "FAIL $method distributed vs batch: $agree"; fail=$((fail + 1)); fi
done
echo "mission: $passed passed, $fail failed"
[[ $fail -eq 0 ]]
