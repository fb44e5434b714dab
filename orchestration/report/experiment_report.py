#!/usr/bin/python3
"""Experiment report: our Table 3 beside the paper's, paired tests, diagnostics and figures.

    experiment_report.py OUT_DIR [--paper-table] [--planner-config PATH] [--max-pilots N]
                                 [--no-figures]

Reads OUT_DIR/flights.csv (one row per flight, report_data.FLIGHT_COLUMNS) and the per-flight
folders OUT_DIR/flights/<report_data.flightDirName(...)>/{timeline.csv,forest.csv}.

A cell is one (pilot style, pilot trust coupling). Within a cell and density, the pair is a
(pilot, seed) flown with both methods; every statistic compares trust-aware - trust-unaware
over those pairs. With one cell the report has one set of tables; with several, one section
per cell. Writes
    OUT_DIR/table3.md               per cell: Table 3 layout (mean +- std over the flights),
                                    ours beside the paper's Table 3 with relative changes,
                                    paired differences (Student-t CI, bootstrap CI of the mean
                                    difference and of the relative change, paired t, Wilcoxon),
                                    diagnostics (trust factors, weights, optimiser, clearance,
                                    intent distance; paired differences with bootstrap CI;
                                    "trust decides" per density), completion, safety and planner
                                    timing; with more than one coupling, the sensitivity of the
                                    method effect to the coupling
    OUT_DIR/paired_differences.csv  one row per cell x density x metric (PAIRED_CSV_METRICS)
    OUT_DIR/diagnostics.csv         one row per cell x density x method: mean and std of each
                                    diagnostic over the flights
    OUT_DIR/figures/*.png           Fig. 5 (trajectories_<forest>), Fig. 6 (trajectory_3d_<forest>),
                                    trust_over_time_<forest> (suffixed _<style>_c<coupling>
                                    when there are several cells), Fig. 4 (weight_curves) and,
                                    with more than one coupling, sensitivity_<metric>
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
# The paired-differences table also covers the minimum clearance (safety, SPEC 5).
PAIRED_METRICS = TABLE3_METRICS + [("min_clearance_m", "Min. clearance (m)", ".3f")]
# paired_differences.csv: the above and the diagnostics that get a paired difference.
PAIRED_CSV_METRICS = PAIRED_METRICS + [
    ("avg_clearance_m", "Avg. clearance (m)", ".3f"),
    ("avg_intent_distance_m", "Intent distance (m)", ".3f"),
]
METRIC_INFO = {key: (header, spec) for key, header, spec in PAIRED_CSV_METRICS}

# Diagnostics table: (key, row header, format), in rd.DIAGNOSTIC_COLUMNS order.
DIAGNOSTICS = [
    ("avg_pilot_trust", "Pilot's own trust", ".3f"),
    ("avg_safety", "Safety factor S", ".3f"),
    ("avg_visibility", "Visibility factor F", ".3f"),
    ("avg_performance", "Performance factor P", ".3f"),
    ("avg_capability", "Capability factor C", ".3f"),
    ("avg_lambda_t", "λ_t", ".2f"),
    ("avg_lambda_o", "λ_o", ".0f"),
    ("lambda_o_coverage", "λ_o coverage (p95 − p5) / Λ_o", ".3f"),
    ("avg_safety_distance_m", "Obstacle threshold Ξ_thr (m)", ".3f"),
    ("avg_trust_spread", "Trust spread among candidates", ".4f"),
    ("trust_decided_share", "Trust-decided share of cycles", ".3f"),
    ("obstacle_active_share", "Obstacle penalty active share", ".3f"),
    ("avg_clearance_m", "Avg. clearance (m)", ".3f"),
    ("clearance_p10_m", "Clearance p10 (m)", ".3f"),
    ("avg_intent_distance_m", "Intent distance (m)", ".3f"),
]
# Paired differences with bootstrap CI in the diagnostics section.
DIAGNOSTIC_PAIRED = ["avg_trust", "avg_clearance_m", "avg_intent_distance_m", "duration_s",
                     "num_inputs"]
# Sensitivity of the method effect to the pilot's trust coupling.
SENSITIVITY_METRICS = ["num_inputs", "duration_s", "avg_trust", "jerk_integral",
                       "avg_clearance_m"]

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


def fmtInterval(low, high, spec):
    if not (math.isfinite(low) and math.isfinite(high)):
        return "n/a"
    return f"[{format(low, spec)}, {format(high, spec)}]"


def fmtPctInterval(low, high):
    if not (math.isfinite(low) and math.isfinite(high)):
        return "n/a"
    return f"[{low:+.1f} %, {high:+.1f} %]"


def relChange(aware, unaware):
    if not (math.isfinite(aware) and math.isfinite(unaware)) or unaware == 0.0:
        return math.nan
    return 100.0 * (aware - unaware) / abs(unaware)


def fmtPct(pct):
    return "n/a" if not math.isfinite(pct) else f"{pct:+.1f} %"


def diffSpec(key):
    """Number format of a paired difference of metric key."""
    spec = METRIC_INFO[key][1]
    return ".2f" if key == "num_inputs" else spec


# ---- the experiment ----------------------------------------------------------------------


class CellView:
    """The flights of one (pilot style, trust coupling) cell, keyed (forest, method, pilot,
    seed). A subject is a (pilot, seed): one pilot in one seeded forest."""

    def __init__(self, style, coupling, by_key, failed=None):
        self.style = style
        self.coupling = coupling
        self.by_key = by_key
        self.failed = failed or {}  # (forest, method, pilot, seed) -> error of a failed flight
        present = {k[0] for k in by_key}
        self.forests = [f for f in rd.FORESTS if f in present] + sorted(present -
                                                                        set(rd.FORESTS))

    @property
    def label(self):
        return f"pilot style {self.style}, trust coupling {rd.formatCoupling(self.coupling)}"

    @property
    def tag(self):
        return f"{self.style}_c{rd.formatCoupling(self.coupling)}"

    def flights(self, forest, method):
        return [r for (f, m, _, _), r in sorted(self.by_key.items())
                if f == forest and m == method]

    def subjects(self, forest):
        return sorted({(p, s) for (f, _, p, s) in self.by_key if f == forest})

    def pairedSubjects(self, forest):
        return [subj for subj in self.subjects(forest)
                if all((forest, m) + subj in self.by_key for m in rd.METHODS)]

    def incompletePairs(self, forest):
        """[(subject, [(method, error or None)])]: the (pilot, seed) of the density with a
        method missing (failed: its error; not in flights.csv: None). The paired statistics
        skip them."""
        keys = [k for k in list(self.by_key) + list(self.failed) if k[0] == forest]
        out = []
        for subj in sorted({(p, s) for (_, _, p, s) in keys}):
            missing = [(m, self.failed.get((forest, m) + subj)) for m in rd.METHODS
                       if (forest, m) + subj not in self.by_key]
            if missing:
                out.append((subj, missing))
        return out

    def row(self, forest, method, subject):
        return self.by_key.get((forest, method) + tuple(subject))

    def cell(self, forest, method, key):
        return rs.meanStd([r[key] for r in self.flights(forest, method)])


def _styleOrder(style):
    return (rd.PILOT_STYLES.index(style) if style in rd.PILOT_STYLES else len(rd.PILOT_STYLES),
            style)


class Experiment:
    """flights.csv split into cells (pilot style, trust coupling), each a CellView."""

    def __init__(self, rows):
        self.notes = []
        self.by_key = {}  # (style, coupling, forest, method, pilot, seed) -> row
        self.failed = []  # rows of flights that failed for good (non-empty `error`)
        for row in rows:
            if row.get(rd.ERROR_COLUMN):
                self.failed.append(row)
                continue
            if row["method"] not in rd.METHODS:
                self.notes.append(f"ignored flight with unknown method '{row['method']}'")
                continue
            key = (row["pilot_style"], float(row["pilot_trust_coupling"]), row["forest"],
                   row["method"], row["pilot"], row["seed"])
            if key in self.by_key:
                self.notes.append(f"duplicate flight {rd.flightDirNameOf(row)}: kept the last row")
            self.by_key[key] = row
        cells, failed = {}, {}
        for (style, coupling, *rest), row in self.by_key.items():
            cells.setdefault((style, coupling), {})[tuple(rest)] = row
        for row in self.failed:
            cell = (row["pilot_style"], float(row["pilot_trust_coupling"]))
            key = (row["forest"], row["method"], row["pilot"], row["seed"])
            failed.setdefault(cell, {})[key] = row[rd.ERROR_COLUMN]
        order = sorted(cells, key=lambda c: (_styleOrder(c[0]), c[1]))
        self.cells = [CellView(style, coupling, cells[(style, coupling)],
                               failed.get((style, coupling)))
                      for style, coupling in order]
        self.styles = sorted({c.style for c in self.cells}, key=_styleOrder)
        self.couplings = sorted({c.coupling for c in self.cells})
        self.forests = [f for f in rd.FORESTS if any(f in c.forests for c in self.cells)]
        self.forests += sorted({f for c in self.cells for f in c.forests} - set(self.forests))

    def rows(self):
        return list(self.by_key.values())


def densityTitle(forest):
    count = rd.TREE_COUNTS.get(forest)
    return f"{forest.capitalize()} ({count} trees)" if count else forest.capitalize()


# ---- Table 3 -----------------------------------------------------------------------------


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


def oursTable(view):
    return table3Lines(view.forests, lambda forest, method: [
        fmtMeanStd(*view.cell(forest, method, key)[:2], spec) for key, _, spec in TABLE3_METRICS
    ])


def paperTable():
    return table3Lines(rd.FORESTS, lambda forest, method: [
        fmtMeanStd(*PAPER_TABLE3[forest][method][key], PAPER_FORMATS[key])
        for key, _, _ in TABLE3_METRICS
    ])


def comparisonTables(view):
    """Per density: rows = metrics, columns = ours (both methods, change) | paper (same)."""
    lines = []
    for forest in view.forests:
        paper = PAPER_TABLE3.get(forest)
        lines += [f"**{densityTitle(forest)}**", "",
                  "| Metric | Ours: unaware | Ours: aware | Ours: change | Paper: unaware | "
                  "Paper: aware | Paper: change |", "|---|---|---|---|---|---|---|"]
        for key, header, spec in TABLE3_METRICS:
            mu, su, _ = view.cell(forest, "trust-unaware", key)
            ma, sa, _ = view.cell(forest, "trust-aware", key)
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


# ---- paired differences ------------------------------------------------------------------


def pairedResults(exp):
    """Paired summaries for every cell x density x PAIRED_CSV_METRICS entry; the pairs are the
    cell's (pilot, seed) flown with both methods. Returns {(style, coupling, forest, metric):
    result dict} in report order."""
    results = {}
    for view in exp.cells:
        for forest in view.forests:
            subjects = view.pairedSubjects(forest)
            for key, header, spec in PAIRED_CSV_METRICS:
                aware = [view.row(forest, "trust-aware", s)[key] for s in subjects]
                unaware = [view.row(forest, "trust-unaware", s)[key] for s in subjects]
                res = rs.pairedSummary(aware, unaware)
                res.update({"pilot_style": view.style, "pilot_trust_coupling": view.coupling,
                            "forest": forest, "metric": key, "header": header, "spec": spec,
                            "relative_change_pct": relChange(res["mean_aware"],
                                                             res["mean_unaware"])})
                results[(view.style, view.coupling, forest, key)] = res
    return results


def cellResults(results, view, metrics):
    return [results[(view.style, view.coupling, forest, key)] for forest in view.forests
            for key in metrics]


def pairedMarkdown(rows):
    lines = ["| Density | Metric | n | Mean diff (aware − unaware) | 95 % CI (t) | "
             "95 % CI (bootstrap) | Rel. change | Rel. change 95 % CI (bootstrap) | t | "
             "p (paired t) | W | p (Wilcoxon) |", "|---" * 12 + "|"]
    for r in rows:
        spec = diffSpec(r["metric"])
        lines.append(
            f"| {r['forest']} | {r['header']} | {r['n']} | {fmtNum(r['mean_diff'], spec)} | "
            f"{fmtInterval(r['ci_low'], r['ci_high'], spec)} | "
            f"{fmtInterval(r['boot_low'], r['boot_high'], spec)} | "
            f"{fmtPct(r['relative_change_pct'])} | "
            f"{fmtPctInterval(r['boot_rel_low_pct'], r['boot_rel_high_pct'])} | "
            f"{fmtNum(r['t'], '.3f')} | {fmtP(r['t_p'])} | {fmtNum(r['wilcoxon_w'], 'g')} | "
            f"{fmtP(r['wilcoxon_p'])} |")
    return lines


PAIRED_CSV_COLUMNS = [
    "pilot_style", "pilot_trust_coupling", "forest", "metric", "n", "mean_unaware", "mean_aware",
    "mean_diff", "ci95_low", "ci95_high", "boot_ci95_low", "boot_ci95_high",
    "relative_change_pct", "boot_rel_ci95_low_pct", "boot_rel_ci95_high_pct", "t_stat",
    "t_pvalue", "wilcoxon_w", "wilcoxon_pvalue", "wilcoxon_method"
]
_PAIRED_CSV_SOURCE = {"ci95_low": "ci_low", "ci95_high": "ci_high", "boot_ci95_low": "boot_low",
                      "boot_ci95_high": "boot_high", "boot_rel_ci95_low_pct": "boot_rel_low_pct",
                      "boot_rel_ci95_high_pct": "boot_rel_high_pct", "t_stat": "t",
                      "t_pvalue": "t_p", "wilcoxon_pvalue": "wilcoxon_p"}


def _csvValue(v):
    return f"{v:.10g}" if isinstance(v, float) else v


def writePairedCsv(path, results):
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(PAIRED_CSV_COLUMNS)
        for r in results.values():
            writer.writerow([_csvValue(r[_PAIRED_CSV_SOURCE.get(c, c)])
                             for c in PAIRED_CSV_COLUMNS])


# ---- diagnostics -------------------------------------------------------------------------


def diagnosticsMarkdown(view, results):
    columns = [(forest, method) for forest in view.forests for method in rd.METHODS]
    short = {"trust-unaware": "unaware", "trust-aware": "aware"}
    lines = ["| Diagnostic | " + " | ".join(f"{f}: {short[m]}" for f, m in columns) + " |",
             "|---" * (len(columns) + 1) + "|",
             "| Flights | " + " | ".join(str(len(view.flights(f, m))) for f, m in columns) +
             " |"]
    for key, header, spec in DIAGNOSTICS:
        lines.append(f"| {header} | " + " | ".join(
            fmtMeanStd(*view.cell(f, m, key)[:2], spec) for f, m in columns) + " |")
    lines += ["", "Paired differences (per (pilot, seed): trust-aware − trust-unaware), "
              "percentile bootstrap 95 % CIs:", "",
              "| Density | Metric | n | Mean diff | 95 % CI (bootstrap) | Rel. change | "
              "Rel. change 95 % CI (bootstrap) |", "|---|---|---|---|---|---|---|"]
    for r in cellResults(results, view, DIAGNOSTIC_PAIRED):
        spec = diffSpec(r["metric"])
        lines.append(
            f"| {r['forest']} | {r['header']} | {r['n']} | {fmtNum(r['mean_diff'], spec)} | "
            f"{fmtInterval(r['boot_low'], r['boot_high'], spec)} | "
            f"{fmtPct(r['relative_change_pct'])} | "
            f"{fmtPctInterval(r['boot_rel_low_pct'], r['boot_rel_high_pct'])} |")
    lines += ["", "Trust decides (trust-aware flights):", ""]
    lines += trustDecidesLines(view)
    return lines


def trustDecidesLines(view):
    """Per density: trust_decided_share of the trust-aware flights (mean, min-max) and the mean
    lambda_o_coverage."""
    lines = []
    for forest in view.forests:
        flights = view.flights(forest, "trust-aware")
        shares = [r["trust_decided_share"] for r in flights
                  if math.isfinite(r["trust_decided_share"])]
        coverage = rs.meanStd([r["lambda_o_coverage"] for r in flights])[0]
        if shares:
            mean_pct = 100.0 * statistics.fmean(shares)
            text = (f"trust decided the selected candidate in {mean_pct:.1f} % of the planning "
                    f"cycles (mean of {len(shares)} flights; min {100.0 * min(shares):.1f} %, "
                    f"max {100.0 * max(shares):.1f} %)")
        elif flights:
            text = "trust_decided_share not recorded"
        else:
            text = "no trust-aware flights"
        cov = (f"λ_o coverage {coverage:.3f} of Λ_o (mean)" if math.isfinite(coverage) else
               "λ_o coverage not recorded")
        lines.append(f"- **{forest}**: {text}; {cov}.")
    return lines


DIAGNOSTICS_CSV_COLUMNS = (["pilot_style", "pilot_trust_coupling", "forest", "method", "flights"] +
                           [f"{key}_{stat}" for key, _, _ in DIAGNOSTICS
                            for stat in ("mean", "std")])


def writeDiagnosticsCsv(path, exp):
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(DIAGNOSTICS_CSV_COLUMNS)
        for view in exp.cells:
            for forest in view.forests:
                for method in rd.METHODS:
                    row = [view.style, _csvValue(view.coupling), forest, method,
                           len(view.flights(forest, method))]
                    for key, _, _ in DIAGNOSTICS:
                        mean, std, _ = view.cell(forest, method, key)
                        row += [_csvValue(mean), _csvValue(std)]
                    writer.writerow(row)


# ---- safety ------------------------------------------------------------------------------


def safetyMarkdown(view):
    lines = ["| Density | Method | Flights | Goal reached | Collisions (total) | Flights with "
             "collisions | Min. clearance (m): min / mean | Planner cycle p50 (ms): median | "
             "Planner cycle p99 (ms): max |", "|---|---|---|---|---|---|---|---|---|"]
    for forest in view.forests:
        for method in rd.METHODS:
            fl = view.flights(forest, method)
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


# ---- sensitivity to the trust coupling ---------------------------------------------------


def sensitivitySeries(exp, results, key):
    """[(style, forest, [(coupling, result), ...])] for metric key, in report order."""
    series = []
    for style in exp.styles:
        for forest in exp.forests:
            points = [(c, results[(style, c, forest, key)]) for c in exp.couplings
                      if (style, c, forest, key) in results]
            if points:
                series.append((style, forest, points))
    return series


def sensitivityMarkdown(exp, results):
    lines = ["Method effect = mean paired difference trust-aware − trust-unaware over the "
             "(pilot, seed) pairs of each cell, with its percentile bootstrap 95 % CI; n = pairs. "
             "The numbers are also in paired_differences.csv.", ""]
    heads = [f"coupling {rd.formatCoupling(c)}" for c in exp.couplings]
    for key in SENSITIVITY_METRICS:
        header = METRIC_INFO[key][0]
        spec = diffSpec(key)
        lines += [f"**{header}**", "", "| Pilot style | Density | " + " | ".join(heads) + " |",
                  "|---" * (len(heads) + 2) + "|"]
        for style, forest, points in sensitivitySeries(exp, results, key):
            by_c = dict(points)
            cells = []
            for c in exp.couplings:
                r = by_c.get(c)
                if r is None:
                    cells.append("–")
                else:
                    cells.append(f"{fmtNum(r['mean_diff'], spec)} "
                                 f"{fmtInterval(r['boot_low'], r['boot_high'], spec)} "
                                 f"(n {r['n']})")
            lines.append(f"| {style} | {forest} | " + " | ".join(cells) + " |")
        lines.append("")
    return lines


# ---- figures -----------------------------------------------------------------------------


def subjectText(subject):
    return f"{subject[0]}/{subject[1]}"


def makeTrajectoryFigures(view, out_dir, fig_dir, max_pilots, suffix, written, notes):
    import report_figures as rf

    prefix = f"{view.label}: " if suffix else ""
    flights_dir = os.path.join(out_dir, "flights")
    for forest in view.forests:
        timelines, trees, missing = {}, {}, []
        for subject in view.subjects(forest):
            for method in rd.METHODS:
                row = view.row(forest, method, subject)
                if row is None:
                    continue
                folder = rd.findFlightDir(flights_dir, row)
                tl = rd.loadTimeline(os.path.join(folder, "timeline.csv"))
                if tl is None or tl["t_s"].size == 0:
                    missing.append(rd.flightDirNameOf(row))
                else:
                    timelines[(method, subject)] = tl
                if trees.get(subject) is None:
                    trees[subject] = rd.loadForest(os.path.join(folder, "forest.csv"))
        flown = sorted({s for (_, s) in timelines})
        if not flown:
            notes.append(f"{prefix}{forest}: no timelines at all ({len(missing)} flights): "
                         "trajectory and trust figures skipped")
            continue
        if missing:
            notes.append(f"{prefix}{forest}: no timeline for {len(missing)} flight(s): "
                         f"{', '.join(missing[:6])}{' ...' if len(missing) > 6 else ''}")
        no_forest = [subjectText(s) for s in flown if trees.get(s) is None]
        if no_forest:
            notes.append(f"{prefix}{forest}: no forest.csv for pilot/seed {', '.join(no_forest)}: "
                         "trees not drawn")

        def flightsOf(subjects):
            return [(m, s[0], timelines[(m, s)]) for s in subjects for m in rd.METHODS
                    if (m, s) in timelines]

        first = trees.get(flown[0])
        forests_equal = first is not None and all(
            trees.get(s) is not None and trees[s].shape == first.shape and
            (trees[s] == first).all() for s in flown)
        if forests_equal and len(flown) > 1:
            panels = [(f"all {len(flown)} pilot/seed pairs (they share one forest)", first,
                       flightsOf(flown))]
            shown = f"all {len(flown)} pilot/seed pairs in one panel (identical forests)"
        else:
            chosen = flown[:max_pilots]
            panels = [(f"pilot {s[0]}, seed {s[1]}", trees.get(s), flightsOf([s])) for s in chosen]
            shown = (f"pilot/seed {', '.join(subjectText(s) for s in chosen)} of {len(flown)}, "
                     "one panel each (every pair has its own seeded forest)")
        name = f"trajectories_{forest}{suffix}.png"
        rf.plotTrajectories(os.path.join(fig_dir, name), forest, panels)
        written.append(os.path.join(fig_dir, name))
        notes.append(f"{name}: {prefix}{shown}")

        subject3d = next((s for s in flown if all((m, s) in timelines for m in rd.METHODS)),
                         flown[0])
        name = f"trajectory_3d_{forest}{suffix}.png"
        rf.plot3d(os.path.join(fig_dir, name),
                  f"{densityTitle(forest)}, pilot {subject3d[0]}, seed {subject3d[1]}"
                  f"{', ' + view.label if suffix else ''}: trust-aware vs trust-unaware",
                  trees.get(subject3d), flightsOf([subject3d]))
        written.append(os.path.join(fig_dir, name))
        notes.append(f"{name}: {prefix}pilot {subject3d[0]}, seed {subject3d[1]}")

        series = {m: [timelines[(m, s)] for s in flown if (m, s) in timelines]
                  for m in rd.METHODS}
        name = f"trust_over_time_{forest}{suffix}.png"
        rf.plotTrustOverTime(os.path.join(fig_dir, name), forest, series)
        written.append(os.path.join(fig_dir, name))
        notes.append(f"{name}: {prefix}" + ", ".join(
            f"{m} n = {len(series[m])}" for m in rd.METHODS))


def makeSensitivityFigures(exp, results, fig_dir, written, notes):
    import report_figures as rf

    for key in SENSITIVITY_METRICS:
        lines = []
        for style, forest, points in sensitivitySeries(exp, results, key):
            label = forest if len(exp.styles) == 1 else f"{forest}, {style}"
            lines.append({"label": label, "forest": forest, "style": style,
                          "x": [c for c, _ in points],
                          "y": [r["mean_diff"] for _, r in points],
                          "low": [r["boot_low"] for _, r in points],
                          "high": [r["boot_high"] for _, r in points]})
        name = f"sensitivity_{key}.png"
        rf.plotSensitivity(os.path.join(fig_dir, name), METRIC_INFO[key][0], lines,
                           exp.styles)
        written.append(os.path.join(fig_dir, name))
        notes.append(f"{name}: method effect on {METRIC_INFO[key][0]} against the trust "
                     f"coupling ({', '.join(rd.formatCoupling(c) for c in exp.couplings)}), "
                     "bootstrap 95 % CI")


def makeFigures(exp, results, out_dir, planner_config, max_pilots):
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

    several = len(exp.cells) > 1
    for view in exp.cells:
        makeTrajectoryFigures(view, out_dir, fig_dir, max_pilots,
                              f"_{view.tag}" if several else "", written, notes)
    if len(exp.couplings) > 1:
        makeSensitivityFigures(exp, results, fig_dir, written, notes)
    return written, notes


# ---- main --------------------------------------------------------------------------------


def cellSections(view, results, level, with_paper):
    """The tables of one cell, headings at Markdown level `level`; the paper's Table 3 after
    ours when with_paper."""
    h = "#" * level
    lines = [f"{h} Ours (Table 3 layout)", ""]
    lines += oursTable(view)
    if with_paper:
        lines += ["", f"{h} Paper ({PAPER_CITATION})", ""]
        lines += paperTable()
    lines += ["", f"{h} Ours beside the paper: relative change trust-aware vs trust-unaware", "",
              "Change = (aware − unaware) / unaware of the means; negative is a reduction.", ""]
    lines += comparisonTables(view)
    lines += [f"{h} Paired differences (per pilot and seed: trust-aware − trust-unaware)", "",
              "Only (pilot, seed) pairs that flew both methods in a density; pairs with a "
              "non-finite value are dropped. Two-sided tests, * = p < 0.05. "
              f"{rs.backendDescription()}. W = min(W+, W−). The bootstrap CIs resample the "
              "pairs; the relative change is (mean aware − mean unaware) / |mean unaware|.", ""]
    lines += pairedMarkdown(cellResults(results, view, [k for k, _, _ in PAIRED_METRICS]))
    lines += [""] + incompletePairsLines(view)
    lines += ["", f"{h} Diagnostics", "",
              "Mean ± std over the flights of each method (n/a: not in flights.csv). Trust "
              "factors S, F, P, C and the pilot's own trust are time averages; λ_t, λ_o, Ξ_thr, "
              "trust spread and the shares are over the planning cycles; intent distance = "
              "Fréchet distance of the chosen candidate to the pilot's own primitive.", ""]
    lines += diagnosticsMarkdown(view, results)
    lines += ["", f"{h} Completion, safety and planner timing", ""]
    lines += safetyMarkdown(view)
    return lines


def incompleteText(subject, missing):
    parts = [f"{m} {'failed: ' + error if error else 'not flown'}" for m, error in missing]
    return f"pilot/seed {subjectText(subject)} ({'; '.join(parts)})"


def incompletePairsLines(view):
    """The pairs the paired statistics skip, per density, with why."""
    skipped = [(forest, subj, missing) for forest in view.forests
               for subj, missing in view.incompletePairs(forest)]
    if not skipped:
        return ["Every (pilot, seed) flew both methods: no pair skipped."]
    lines = [f"Skipped {len(skipped)} incomplete pair(s) (a method failed or was not flown; "
             "they are in no paired statistic above):", ""]
    lines += [f"- {forest}: {incompleteText(subj, missing)}" for forest, subj, missing in skipped]
    return lines


def failedFlightsLines(exp):
    return [f"- `{rd.flightDirNameOf(r)}`: {r[rd.ERROR_COLUMN]}" for r in exp.failed]


def buildMarkdown(exp, results, figure_notes, out_dir):
    rows = exp.rows()
    n = len(rows)
    goals = sum(r["reached_goal"] for r in rows)
    collisions = sum(r["collisions"] for r in rows)
    pairs = "; ".join(
        f"{view.label}: " + ", ".join(f"{f} {len(view.pairedSubjects(f))}" for f in view.forests)
        for view in exp.cells)
    lines = [
        "# trustfly experiment: Table 3 reproduction", "",
        f"Source: `{os.path.join(out_dir, 'flights.csv')}`: {n} flights, {goals} reached the "
        f"goal, {collisions} collisions in total. Paired (pilot, seed) per density: {pairs}.",
        "Each cell is mean ± sample standard deviation (ddof = 1) over the flights "
        "(all flights, goal reached or not). Jerk integral = ∫‖j‖² dt of the executed "
        "reference (SPEC 5), in m²/s⁵ (the paper prints m²/s³).", ""
    ]
    if exp.failed:
        lines[3:3] = [f"{len(exp.failed)} flight(s) failed for good and are left out of every "
                      "table and statistic (see Failed flights)."]
    if len(exp.cells) == 1:
        lines += cellSections(exp.cells[0], results, 2, with_paper=True)
    else:
        lines += [f"## Paper ({PAPER_CITATION})", ""]
        lines += paperTable()
        for view in exp.cells:
            lines += ["", f"## {view.label[0].upper()}{view.label[1:]}", ""]
            lines += cellSections(view, results, 3, with_paper=False)
    if len(exp.couplings) > 1:
        lines += ["", "## Sensitivity to the pilot's trust coupling", ""]
        lines += sensitivityMarkdown(exp, results)
    if exp.failed:
        lines += ["", "## Failed flights", ""] + failedFlightsLines(exp)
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
                        help="pilot/seed pairs drawn in trajectories_<forest>.png (default 4)")
    parser.add_argument("--no-figures", action="store_true", help="tables only")
    args = parser.parse_args(argv)

    try:
        rows = rd.loadFlights(os.path.join(args.out_dir, "flights.csv"))
    except rd.ReportInputError as e:
        print(f"experiment_report: error: {e}", file=sys.stderr)
        return 2
    exp = Experiment(rows)
    if not exp.by_key and exp.failed:
        print(f"experiment_report: error: all {len(exp.failed)} flights in "
              f"{os.path.join(args.out_dir, 'flights.csv')} failed (their `error` column says "
              "why); nothing to report", file=sys.stderr)
        return 2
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
            figures, figure_notes = makeFigures(exp, results, args.out_dir, args.planner_config,
                                                max(1, args.max_pilots))
        except rd.ReportInputError as e:
            figure_notes.append(f"figures stopped: {e}")
            print(f"experiment_report: warning: {e}", file=sys.stderr)

    table_path = os.path.join(args.out_dir, "table3.md")
    with open(table_path, "w") as f:
        f.write(buildMarkdown(exp, results, figure_notes, args.out_dir))
    csv_path = os.path.join(args.out_dir, "paired_differences.csv")
    writePairedCsv(csv_path, results)
    diag_path = os.path.join(args.out_dir, "diagnostics.csv")
    writeDiagnosticsCsv(diag_path, exp)

    if args.paper_table:
        for view in exp.cells:
            if len(exp.cells) > 1:
                print(f"### {view.label}\n")
            print("\n".join(comparisonTables(view)))
    print(f"experiment_report: wrote {table_path}, {csv_path}, {diag_path} and {len(figures)} "
          f"figures in {os.path.join(args.out_dir, 'figures')}")
    skipped = sum(len(v.incompletePairs(f)) for v in exp.cells for f in v.forests)
    if exp.failed or skipped:
        print(f"experiment_report: note: {len(exp.failed)} failed flight(s) left out, "
              f"{skipped} incomplete pair(s) skipped by the paired statistics (listed in "
              f"{table_path})")
    warnings = [n for n in figure_notes
                if "no timeline" in n or "skipped" in n or "stopped" in n]
    for note in warnings[:4]:
        print(f"experiment_report: note: {note}")
    if len(warnings) > 4:
        print(f"experiment_report: note: {len(warnings) - 4} more such notes in {table_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
