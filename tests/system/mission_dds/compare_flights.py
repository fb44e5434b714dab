#!/usr/bin/env python3
"""Compares two flights' report folders (metrics.json + timeline.csv) value for value.

A lockstep distributed flight and the batch flight of the same forest, seed, pilot and method are
equal in everything but wall time (the planner's cycle times) and the synthetic pilot's own trust,
which no message carries (docs/loop.md, "Batch and distributed"). Used by fly_both_methods.sh
--compare-batch and by tests/system/faults/fault_mission.py (resume).

  compare_flights.py DIST_DIR BATCH_DIR   prints "ok: identical, ..." or the differences; exit 0/1
Python 3 standard library only.
"""
import csv
import json
import os
import sys

WALL_OR_PRIVATE = {"planner_cycle_ms_p50", "planner_cycle_ms_p99", "avg_pilot_trust",
                   "planner_ms", "pilot_trust"}


def compare(dist_dir, batch_dir):
    """(metrics of dist, metrics of batch, problems, timeline rows of dist): the timelines have
    the same columns, and every metric and timeline value outside WALL_OR_PRIVATE must be equal;
    the first differing row is reported."""
    d, b = (json.load(open(os.path.join(p, "metrics.json"))) for p in (dist_dir, batch_dir))
    problems = [f"{k}: {d.get(k)} vs {b.get(k)}" for k in sorted(set(d) | set(b))
                if k not in WALL_OR_PRIVATE and d.get(k) != b.get(k)]
    rows = [list(csv.DictReader(open(os.path.join(p, "timeline.csv"))))
            for p in (dist_dir, batch_dir)]
    columns = [list(r[0]) if r else [] for r in rows]
    if columns[0] != columns[1]:
        problems.append(f"timeline columns differ: {','.join(columns[0])} vs {','.join(columns[1])}")
    if len(rows[0]) != len(rows[1]):
        problems.append(f"timeline rows {len(rows[0])} vs {len(rows[1])}")
    for i, (rd, rb) in enumerate(zip(*rows)):
        cols = [k for k in rd if k not in WALL_OR_PRIVATE and rd[k] != rb.get(k)]
        if cols:
            problems.append(f"timeline row {i + 1} (t = {rd['t_s']} s) first differs in "
                            + ", ".join(f"{k} {rd[k]} vs {rb.get(k)}" for k in cols[:4]))
            break
    return d, b, problems, len(rows[0])


def main(argv):
    if len(argv) != 3:
        print(__doc__.strip().splitlines()[-2].strip(), file=sys.stderr)
        return 2
    d, _, problems, rows = compare(argv[1], argv[2])
    shown = (f"{d['duration_s']:.2f} s, {d['distance_m']:.2f} m, {d['num_inputs']} inputs, "
             f"{rows} rows")
    print(("; ".join(problems[:6]) + " | ") if problems else "ok: identical, ", end="")
    print(shown)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
