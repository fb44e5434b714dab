#!/usr/bin/python3
"""Experiment report: our Table 3 beside the paper's, paired tests and figures (issue 8).

    experiment_report.py OUT_DIR [--paper-table] [--planner-config PATH] [--max-pilots N]
                                 [--no-figures]

Reads OUT_DIR/flights.csv (one row per flight) and the per-flight folders
OUT_DIR/flights/<forest>_<method>_p<pilot>/{timeline.csv,forest.csv}; writes
    OUT_DIR/table3.md               Table 3 layout (mean +- std over pilots), the paper's
                                    Table 3, relative changes, paired differences, completion,
                                    safety and planner timing
    OUT_DIR/paired_differences.csv  one row per density x metric
    OUT_DIR/figures/*.png           Fig. 5 (top-down), Fig. 6 (3-D), Fig. 4 (weights), trust
--paper-table also prints the ours-vs-paper comparison (Markdown) to stdout, for the README.
Missing timelines or forests skip the figures that need them (noted in table3.md).
Exit codes: 0 written; 2 no flights or unreadable inputs (message on stderr).
"""
import argparse
import csv
import math
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import report_data as rd  # noqa: E402
import report_stats as rs  # noqa: E402

# Table 3 metrics: (key in flights.csv, column header, number format of our cells).
TABLE3_METRICS = [
    ("distance_m", "Distance (m)", ".2f"),
    ("duration_s", "Duration (s)", ".2f"),
    ("avg_velocity_mps", "Avg. Vel. (m/s)", ".2f"),
    ("jerk_integral", "Jerk Integral (m²/s⁵)", ".2f"),
    ("num_inputs", "Num. Inputs", ".1f"),
    ("avg_trust", "Avg. Trust", ".3f"),
]
# Paired tests also cover the minimum clearance (safety, SPEC 5).
PAIRED_METRICS = TABLE3_METRICS + [("min_clearance_m", "Min. clearance (m)", ".3f")]

# Zhuang et al., "Enhancing Human-Machine Collaboration: A Trust-Aware Trajectory Planning
# Framework for Assistive Aerial Teleoperation", Machines 2025, 13, 876, sec. 6.2, Table 3
# ("Results for the random forest environment"): mean +- std over 15 operators.
# Copied verbatim; the paper prints the jerk-integral unit as m^2/s^3.
PAPER_TABLE3 = {
    "sparse": {
        "trust-unaware": {"distance_m": (71.15, 0.06), "duration_s": (46.62, 1.49),
                          "avg_velocity_mps": (1.53, 0.05), "jerk_integral": (27.49, 1.63),
                          "num_inputs": (39, 4), "avg_trust": (0.744, 0.013)},
        "trust-aware": {"distance_m": (70.04, 0.63), "duration_s": (45.53, 0.47),
                        "avg_velocity_mps": (1.54, 0.02), "jerk_integral": (21.30, 3.39),
                        "num_inputs": (34, 3), "avg_trust": (0.813, 0.016)},
    },
    "medium": {
        "trust-unaware": {"distance_m": (71.33, 1.16), "duration_s": (48.88, 1.71),
                          "avg_velocity_mps": (1.46, 0.06), "jerk_integral": (44.88, 10.38),
                          "num_inputs": (45, 7), "avg_trust": (0.657, 0.015)},
        "trust-aware": {"distance_m": (70.29, 2.44), "duration_s": (45.84, 2.39),
                        "avg_velocity_mps": (1.52, 0.03), "jerk_integral": (31.48, 10.60),
                        "num_inputs": (34, 5), "avg_trust": (0.750, 0.013)},
    },
    "dense": {
        "trust-unaware": {"distance_m": (71.73, 1.71), "duration_s": (54.89, 5.29),
                          "avg_velocity_mps": (1.31, 0.14), "jerk_integral": (84.69, 9.68),
                          "num_inputs": (56, 8), "avg_trust": (0.611, 0.017)},
        "trust-aware": {"distance_m": (71.38, 2.00), "duration_s": (49.86, 1.05),
                        "avg_velocity_mps": (1.43, 0.08), "jerk_integral": (48.11, 9.44),
                        "num_inputs": (43, 5), "avg_trust": (0.693, 0.023)},
    },
}
PAPER_FORMATS = {"distance_m": ".2f", "duration_s": ".2f", "avg_velocity_mps": ".2f",
                 "jerk_integral": ".2f", "num_inputs": ".0f", "avg_trust": ".3f"}
PAPER_CITATION = "Zhuang et al., Machines 2025, 13, 876, Table 3"


def fmtNum(value, spec):
    if value is None or not math.isfinite(value):
        return "n/a" if value is None or math.isnan(value) else ("+inf" if value > 0 else "-inf")
    return format(value, spec)


def fmtMeanStd(mean, std, spec):
    if not math.isfinite(mean):
        return "n/a"
    if not math.isfinite(std):
        return f"{format(mean, spec)}"  # a single flight: no spread
    return f"{format(mean, spec)} ± {format(std, spec)}"


def fmtP(p):
    if p is None or not math.isfinite(p):
        return "n/a"
    text = "<0.001" if p < 0.001 else f"{p:.3g}"
    return text + (" *" if p < 0.05 else "")


def relChange(aware, unaware):
    if not (math.isfinite(aware) and math.isfinite(unaware)) or unaware == 0.0:
        return math.nan
    return 100.0 * (aware - unaware) / abs(unaware)


def fmtPct(pct):
    return "n/a" if not math.isfinite(pct) else f"{pct:+.1f} %"


class Experiment:
    """flights.csv indexed by density, method and pilot."""

    def __init__(self, rows):
        self.notes = []
        self.by_key = {}
        for row in rows:
            if row["method"] not in rd.METHODS:
                self.notes.append(f"ignored flight with unknown method '{row['method']}'")
                continue
            key = (row["forest"], row["method"], row["pilot"])
            if key in self.by_key:
                self.notes.append(f"duplicate flight {rd.flightDirName(*key)}: kept the last row")
            self.by_key[key] = row
        present = {k[0] for k in self.by_key}
        self.forests = [f for f in rd.FORESTS if f in present] + sorted(present -
                                                                        set(rd.FORESTS))

    def flights(self, forest, method):
        return [r for (f, m, _), r in sorted(self.by_key.items()) if f == forest and m == method]

    def pilots(self, forest):
        return sorted({p for (f, _, p) in self.by_key if f == forest})

    def pairedPilots(self, forest):
        return [p for p in self.pilots(forest)
                if all((forest, m, p) in self.by_key for m in rd.METHODS)]

    def cell(self, forest, method, key):
        return rs.meanStd([r[key] for r in self.flights(forest, method)])


def densityTitle(forest):
    count = rd.TREE_COUNTS.get(forest)
    return f"{forest.capitalize()} ({count} trees)" if count else forest.capitalize()


def table3Lines(forests, cells):
    """Table 3 layout: a bold density row, then one row per method; columns are the metrics.

    cells(forest, method) -> list of cell strings, one per TABLE3_METRICS entry.
    """
    lines = ["| Approach | " + " | ".join(h for _, h, _ in TABLE3_METRICS) + " |",
             "|---" * (len(TABLE3_METRICS) + 1) + "|"]
    for forest in forests:
        lines.append(f"| **{densityTitle(forest)}** |" + " |" * len(TABLE3_METRICS))
        for method in rd.METHODS:
            lines.append(f"| {rd.METHOD_LABELS[method]} | " + " | ".join(cells(forest, method)) +
                         " |")
    return lines


def oursTable(exp):
    return table3Lines(exp.forests, lambda forest, method: [
        fmtMeanStd(*exp.cell(forest, method, key)[:2], spec) for key, _, spec in TABLE3_METRICS
    ])


def paperTable():
    return table3Lines(rd.FORESTS, lambda forest, method: [
        fmtMeanStd(*PAPER_TABLE3[forest][method][key], PAPER_FORMATS[key])
        for key, _, _ in TABLE3_METRICS
    ])


def comparisonTables(exp):
    """Per density: rows = metrics, columns = ours (both methods, change) | paper (same)."""
    lines = []
    for forest in exp.forests:
        paper = PAPER_TABLE3.get(forest)
        lines += [f"**{densityTitle(forest)}**", "",
                  "| Metric | Ours: unaware | Ours: aware | Ours: change | Paper: unaware | "
                  "Paper: aware | Paper: change |", "|---|---|---|---|---|---|---|"]
        for key, header, spec in TABLE3_METRICS:
            mu, su, _ = exp.cell(forest, "trust-unaware", key)
            ma, sa, _ = exp.cell(forest, "trust-aware", key)
            row = [header, fmtMeanStd(mu, su, spec), fmtMeanStd(ma, sa, spec),
                   fmtPct(relChange(ma, mu))]
            if paper:
                pu, pa = paper["trust-unaware"][key], paper["trust-aware"][key]
                row += [fmtMeanStd(*pu, PAPER_FORMATS[key]), fmtMeanStd(*pa, PAPER_FORMATS[key]),
                        fmtPct(relChange(pa[0], pu[0]))]
            else:
                row += ["-", "-", "-"]
            lines.append("| " + " | ".join(row) + " |")
        lines.append("")
    return lines


def pairedResults(exp):
    results = []
    for forest in exp.forests:
        pilots = exp.pairedPilots(forest)
        for key, header, spec in PAIRED_METRICS:
            aware = [exp.by_key[(forest, "trust-aware", p)][key] for p in pilots]
            unaware = [exp.by_key[(forest, "trust-unaware", p)][key] for p in pilots]
            res = rs.pairedSummary(aware, unaware)
            res.update({"forest": forest, "metric": key, "header": header, "spec": spec,
                        "relative_change_pct": relChange(res["mean_aware"],
                                                         res["mean_unaware"])})
            results.append(res)
    return results


def pairedMarkdown(results):
    lines = ["| Density | Metric | n | Mean diff (aware − unaware) | 95 % CI | t | p (paired t) | "
             "W | p (Wilcoxon) |", "|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        spec = r["spec"] if r["metric"] != "num_inputs" else ".2f"
        ci = (f"[{fmtNum(r['ci_low'], spec)}, {fmtNum(r['ci_high'], spec)}]"
              if math.isfinite(r["ci_low"]) else "n/a")
        lines.append(
            f"| {r['forest']} | {r['header']} | {r['n']} | {fmtNum(r['mean_diff'], spec)} | {ci} "
            f"| {fmtNum(r['t'], '.3f')} | {fmtP(r['t_p'])} | {fmtNum(r['wilcoxon_w'], 'g')} | "
            f"{fmtP(r['wilcoxon_p'])} |")
    return lines


def writePairedCsv(path, results):
    columns = ["forest", "metric", "n", "mean_unaware", "mean_aware", "mean_diff", "ci95_low",
               "ci95_high", "relative_change_pct", "t_stat", "t_pvalue", "wilcoxon_w",
               "wilcoxon_pvalue", "wilcoxon_method"]
    source = {"ci95_low": "ci_low", "ci95_high": "ci_high", "t_stat": "t", "t_pvalue": "t_p",
              "wilcoxon_pvalue": "wilcoxon_p"}
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        for r in results:
            row = []
            for c in columns:
                v = r[source.get(c, c)]
                row.append(f"{v:.10g}" if isinstance(v, float) else v)
            writer.writerow(row)


def safetyMarkdown(exp):
    lines = ["| Density | Method | Flights | Goal reached | Collisions (total) | Flights with "
             "collisions | Min. clearance (m): min / mean | Planner cycle p50 (ms): median | "
             "Planner cycle p99 (ms): max |", "|---|---|---|---|---|---|---|---|---|"]
    for forest in exp.forests:
        for method in rd.METHODS:
            fl = exp.flights(forest, method)
            if not fl:
                continue
            clear = [r["min_clearance_m"] for r in fl if math.isfinite(r["min_clearance_m"])]
            p50 = [r["planner_cycle_ms_p50"] for r in fl
                   if math.isfinite(r["planner_cycle_ms_p50"])]
            p99 = [r["planner_cycle_ms_p99"] for r in fl
                   if math.isfinite(r["planner_cycle_ms_p99"])]
            median_p50 = statistics.median(p50) if p50 else math.nan
            lines.append(
                f"| {forest} | {rd.METHOD_LABELS[method]} | {len(fl)} | "
                f"{sum(r['reached_goal'] for r in fl)}/{len(fl)} | "
                f"{sum(r['collisions'] for r in fl)} | {sum(r['collisions'] > 0 for r in fl)} | "
                f"{fmtNum(min(clear), '.3f') if clear else 'n/a'} / "
                f"{fmtNum(sum(clear) / len(clear), '.3f') if clear else 'n/a'} | "
                f"{fmtNum(median_p50, '.2f')} | {fmtNum(max(p99), '.2f') if p99 else 'n/a'} |")
    return lines


# ---- figures -----------------------------------------------------------------------------


def seedOf(exp, forest, pilot):
    row = exp.by_key.get((forest, "trust-aware", pilot)) or exp.by_key.get(
        (forest, "trust-unaware", pilot))
    return row["seed"] if row else "?"


def makeFigures(exp, out_dir, planner_config, max_pilots):
    """Writes the figures; returns (written paths, notes)."""
    import report_figures as rf  # matplotlib is imported only when figures are made

    fig_dir = os.path.join(out_dir, "figures")
    os.makedirs(fig_dir, exist_ok=True)
    written, notes = [], []

    params, source = rd.loadTrustWeights(planner_config)
    path = os.path.join(fig_dir, "weight_curves.png")
    rf.plotWeightCurves(path, params, source)
    written.append(path)
    notes.append(f"weight_curves.png: parameters from {source}")

    for forest in exp.forests:
        timelines, trees, missing = {}, {}, []
        for pilot in exp.pilots(forest):
            for method in rd.METHODS:
                if (forest, method, pilot) not in exp.by_key:
                    continue
                folder = os.path.join(out_dir, "flights", rd.flightDirName(forest, method, pilot))
                tl = rd.loadTimeline(os.path.join(folder, "timeline.csv"))
                if tl is None or tl["t_s"].size == 0:
                    missing.append(rd.flightDirName(forest, method, pilot))
                else:
                    timelines[(method, pilot)] = tl
                if pilot not in trees or trees[pilot] is None:
                    trees[pilot] = rd.loadForest(os.path.join(folder, "forest.csv"))
        if missing:
            notes.append(f"{forest}: no timeline for {len(missing)} flight(s): "
                         f"{', '.join(missing[:6])}{' ...' if len(missing) > 6 else ''}")
        flown = sorted({p for (_, p) in timelines})
        if not flown:
            notes.append(f"{forest}: no timelines at all: trajectory and trust figures skipped")
            continue
        no_forest = [p for p in flown if trees.get(p) is None]
        if no_forest:
            notes.append(f"{forest}: no forest.csv for pilot(s) {no_forest}: trees not drawn")

        def flightsOf(pilots):
            return [(m, p, timelines[(m, p)]) for p in pilots for m in rd.METHODS
                    if (m, p) in timelines]

        forests_equal = all(
            trees.get(p) is not None and trees.get(flown[0]) is not None and
            trees[p].shape == trees[flown[0]].shape and (trees[p] == trees[flown[0]]).all()
            for p in flown)
        if forests_equal and len(flown) > 1:
            panels = [(f"all {len(flown)} pilots (they share one forest)", trees[flown[0]],
                       flightsOf(flown))]
            shown = f"all {len(flown)} pilots in one panel (identical forests)"
        else:
            chosen = flown[:max_pilots]
            panels = [(f"pilot {p} (seed {seedOf(exp, forest, p)})", trees.get(p),
                       flightsOf([p])) for p in chosen]
            shown = (f"pilots {', '.join(map(str, chosen))} of {len(flown)}, one panel each "
                     "(every pilot has its own seeded forest)")
        path = os.path.join(fig_dir, f"trajectories_{forest}.png")
        rf.plotTrajectories(path, forest, panels)
        written.append(path)
        notes.append(f"trajectories_{forest}.png: {shown}")

        pilot3d = next((p for p in flown if all((m, p) in timelines for m in rd.METHODS)),
                       flown[0])
        path = os.path.join(fig_dir, f"trajectory_3d_{forest}.png")
        rf.plot3d(path, f"{densityTitle(forest)}, pilot {pilot3d}: trust-aware vs trust-unaware",
                  trees.get(pilot3d), flightsOf([pilot3d]))
        written.append(path)
        notes.append(f"trajectory_3d_{forest}.png: pilot {pilot3d}")

        series = {m: [timelines[(m, p)] for p in flown if (m, p) in timelines]
                  for m in rd.METHODS}
        path = os.path.join(fig_dir, f"trust_over_time_{forest}.png")
        rf.plotTrustOverTime(path, forest, series)
        written.append(path)
        notes.append(f"trust_over_time_{forest}.png: " + ", ".join(
            f"{m} n = {len(series[m])}" for m in rd.METHODS))
    return written, notes


# ---- main --------------------------------------------------------------------------------


def buildMarkdown(exp, results, figure_notes, out_dir):
    n = len(exp.by_key)
    goals = sum(r["reached_goal"] for r in exp.by_key.values())
    collisions = sum(r["collisions"] for r in exp.by_key.values())
    pilots = {f: len(exp.pairedPilots(f)) for f in exp.forests}
    lines = [
        "# trustfly experiment: Table 3 reproduction", "",
        f"Source: `{os.path.join(out_dir, 'flights.csv')}`: {n} flights, {goals} reached the "
        f"goal, {collisions} collisions in total. Paired pilots per density: " +
        ", ".join(f"{f} {k}" for f, k in pilots.items()) + ".",
        "Each cell is mean ± sample standard deviation (ddof = 1) over the pilots' flights "
        "(all flights, goal reached or not). Jerk integral = ∫‖j‖² dt of the executed "
        "reference (SPEC 5), in m²/s⁵ (the paper prints m²/s³).", "",
        "## Ours (Table 3 layout)", ""
    ]
    lines += oursTable(exp)
    lines += ["", f"## Paper ({PAPER_CITATION})", ""]
    lines += paperTable()
    lines += ["", "## Ours beside the paper: relative change trust-aware vs trust-unaware", "",
              "Change = (aware − unaware) / unaware of the means; negative is a reduction.", ""]
    lines += comparisonTables(exp)
    lines += ["## Paired differences (per pilot: trust-aware − trust-unaware)", "",
              "Only pilots that flew both methods in a density; pairs with a non-finite value "
              "are dropped. Two-sided tests, * = p < 0.05. "
              f"{rs.backendDescription()}. W = min(W+, W−).", ""]
    lines += pairedMarkdown(results)
    lines += ["", "## Completion, safety and planner timing", ""]
    lines += safetyMarkdown(exp)
    lines += ["", "## Figures", ""]
    lines += [f"- {note}" for note in figure_notes] or ["- none"]
    if exp.notes:
        lines += ["", "## Input notes", ""] + [f"- {note}" for note in exp.notes]
    return "\n".join(lines) + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("out_dir", help="the experiment's output folder (has flights.csv)")
    parser.add_argument("--paper-table", action="store_true",
                        help="also print our table beside the paper's (Markdown) to stdout")
    parser.add_argument("--planner-config", default=None,
                        help=f"planner YAML for Fig. 4 (default {rd.DEFAULT_PLANNER_CONFIG})")
    parser.add_argument("--max-pilots", type=int, default=4,
                        help="pilots drawn in trajectories_<forest>.png (default 4)")
    parser.add_argument("--no-figures", action="store_true", help="tables only")
    args = parser.parse_args(argv)

    try:
        rows = rd.loadFlights(os.path.join(args.out_dir, "flights.csv"))
    except rd.ReportInputError as e:
        print(f"experiment_report: error: {e}", file=sys.stderr)
        return 2
    exp = Experiment(rows)
    if not exp.by_key:
        print(f"experiment_report: error: no flights in {os.path.join(args.out_dir, 'flights.csv')}"
              " (the experiment produced no rows; nothing to report)", file=sys.stderr)
        return 2

    results = pairedResults(exp)
    figures, figure_notes = [], []
    if args.no_figures:
        figure_notes.append("figures not requested (--no-figures)")
    else:
        try:
            figures, figure_notes = makeFigures(exp, args.out_dir, args.planner_config,
                                                max(1, args.max_pilots))
        except rd.ReportInputError as e:
            figure_notes.append(f"figures stopped: {e}")
            print(f"experiment_report: warning: {e}", file=sys.stderr)

    table_path = os.path.join(args.out_dir, "table3.md")
    with open(table_path, "w") as f:
        f.write(buildMarkdown(exp, results, figure_notes, args.out_dir))
    csv_path = os.path.join(args.out_dir, "paired_differences.csv")
    writePairedCsv(csv_path, results)

    if args.paper_table:
        print("\n".join(comparisonTables(exp)))
    print(f"experiment_report: wrote {table_path}, {csv_path} and {len(figures)} figures in "
          f"{os.path.join(args.out_dir, 'figures')}")
    for note in figure_notes:
        if "no timeline" in note or "skipped" in note or "stopped" in note:
            print(f"experiment_report: note: {note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
