#!/usr/bin/env bash
# System test: a sparse-forest mission through the five real services over DDS (lockstep),
# once with each method: the goal is reached with zero collisions, and the report is complete.
# With --compare-batch, also the same flight in batch mode (trustfly-mission, every core in one
# process), which must agree with the distributed one within the tolerances below (docs/loop.md:
# same stages, same order). NOT part of the ctest entry yet: measured on 2026-12-15 the lockstep
# distributed flight differs from the batch one by ~10-20 % in duration and inputs, so this check
# fails today. The timelines are identical up to t = 0.60 s; at 0.65 s y, vy and yaw differ at
# the 1e-12 level (the wire's conversions of the state), and the closed loop amplifies that into
# another flight. Once batch applies the same conversions the comparison can be made exact.
#   usage: fly_both_methods.sh [BUILD_DIR] [--compare-batch]   (default: the repository's build/)
set -uo pipefail
root=$(cd "$(dirname "$0")/../../.." && pwd)
build=${1:-${TRUSTFLY_BUILD_DIR:-$root/build}}
compare_batch=0; [[ ${2:-} == --compare-batch ]] && compare_batch=1
export TRUSTFLY_BUILD_DIR=$build
# Agreement tolerances, relative: duration and distance 3 %, operator inputs 5 % (+2 inputs).
tol_rel=0.03; tol_inputs_rel=0.05; tol_inputs_abs=2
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

  [[ $compare_batch -eq 1 ]] || continue
  batch="$work/$method-batch"
  if ! "$build/services/mission/trustfly-mission" --forest sparse --method "$method" --pilot 1 \
       --seed 1 --out "$batch" --quiet > "$work/$method-batch.log" 2>&1; then
    echo "FAIL $method: batch flight failed"; tail -20 "$work/$method-batch.log"; fail=$((fail + 1)); continue
  fi
  agree=$(/usr/bin/python3 - "$out/metrics.json" "$batch/metrics.json" $tol_rel $tol_inputs_rel $tol_inputs_abs <<'PY'
import json, sys
d, b = (json.load(open(p)) for p in sys.argv[1:3])
tol, tol_in_rel, tol_in_abs = float(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5])
problems, shown = [], []
for key in ("duration_s", "distance_m"):
    rel = abs(d[key] - b[key]) / max(abs(b[key]), 1e-9)
    shown.append(f"{key} {d[key]:.2f} vs {b[key]:.2f}")
    if rel > tol: problems.append(f"{key} differs by {100 * rel:.1f} % (> {100 * tol:.0f} %)")
di, bi = d["num_inputs"], b["num_inputs"]
shown.append(f"inputs {di} vs {bi}")
if abs(di - bi) > tol_in_abs + tol_in_rel * bi: problems.append(f"num_inputs {di} vs {bi}")
if d["reached_goal"] != b["reached_goal"]: problems.append("reached_goal differs")
print(("; ".join(problems) + " | ") if problems else "ok: ", end="")
print(", ".join(shown))
PY
)
  if [[ $agree == ok* ]]; then echo "PASS $method distributed = batch: $agree"; passed=$((passed + 1));
  else echo "FAIL $method distributed vs batch: $agree"; fail=$((fail + 1)); fi
done
echo "mission: $passed passed, $fail failed"
[[ $fail -eq 0 ]]
