#!/usr/bin/python3
"""Single-flight plot for `trustfly fly`'s report folder.

    flight_report.py FLIGHT_DIR [--color speed|trust]

Reads FLIGHT_DIR/timeline.csv (required), forest.csv and metrics.json (optional) and writes
FLIGHT_DIR/trajectory.png: top-down over the forest, the path coloured by speed (default) or
system trust, start (green) and end (red) marked, collisions marked with a cross.
Prints nothing on success (exit 0); errors go to stderr with exit code 2.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import report_data as rd  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("flight_dir", help="folder with timeline.csv, forest.csv, metrics.json")
    parser.add_argument("--color", choices=["speed", "trust"], default="speed",
                        help="what the path colour shows (default speed)")
    args = parser.parse_args(argv)
    try:
        timeline = rd.loadTimeline(os.path.join(args.flight_dir, "timeline.csv"))
        if timeline is None:
            raise rd.ReportInputError(f"{os.path.join(args.flight_dir, 'timeline.csv')}: not found")
        if timeline["t_s"].size == 0:
            raise rd.ReportInputError(
                f"{os.path.join(args.flight_dir, 'timeline.csv')}: no rows")
        trees = rd.loadForest(os.path.join(args.flight_dir, "forest.csv"))
        metrics = rd.loadMetrics(os.path.join(args.flight_dir, "metrics.json"))
    except rd.ReportInputError as e:
        print(f"flight_report: error: {e}", file=sys.stderr)
        return 2
    import report_figures as rf  # matplotlib only once the inputs are known to be good

    rf.plotFlight(os.path.join(args.flight_dir, "trajectory.png"), timeline, trees, metrics,
                  args.color)
    return 0


if __name__ == "__main__":
    sys.exit(main())
