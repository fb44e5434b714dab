#!/usr/bin/python3
"""Sweep report: every metric against every swept config key, with bootstrap 95 % CIs.

    sweep_report.py OUT_DIR [--no-figures]

Reads OUT_DIR/results.csv (`trustfly sweep`: one row per flight, the swept keys first, then the
flights.csv columns, `error` and `flight`) and OUT_DIR/sweep.json (the swept keys and their
values in the sweep file's order). Failed flights (non-empty error) are listed and left out of
every statistic. Writes
    OUT_DIR/sweep.md                   per combination of the swept values, density and method:
                                       flights, goal reached, collisions and the mean of the
                                       TABLE_METRICS with its bootstrap 95 % CI; then the method
                                       effect (trust-aware - trust-unaware, mean paired
                                       difference over the pilot/seed pairs, bootstrap 95 % CI);
                                       failed flights; the figures
    OUT_DIR/figures/<metric>_vs_<key>.png
                                       per FIGURE_METRICS metric and swept key: the mean per
                                       method and density against the key's value, and the
                                       method effect per density (error bars: bootstrap 95 %
                                       CI; other swept keys, styles and couplings pooled)
A pair is one (pilot, seed, style, coupling, values of every swept key) flown with both
methods. The bootstrap is report_stats' (percentile, fixed seed): the report is deterministic.
Exit codes: 0 written; 2 missing or malformed inputs (message on stderr).
"""
import argparse
import csv
import json
import math
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import experiment_report as er  # noqa: E402
import report_data as rd  # noqa: E402
import report_stats as rs  # noqa: E402

# sweep.md's tables (key in results.csv); their headers and formats are experiment_report's.
TABLE_METRICS = ["duration_s", "num_inputs", "jerk_integral", "avg_trust", "min_clearance_m"]
# One figure per metric and swept key: Table 3's, the clearances and the intent distance.
FIGURE_METRICS = [key for key, _, _ in er.PAIRED_CSV_METRICS]
IDENTITY = ["forest", "method", "pilot", "seed", "pilot_style", "pilot_trust_coupling"]


class SweepInputError(RuntimeError):
    """results.csv or sweep.json is missing or malformed; the message says which and why."""


def _number(text):
    text = (text or "").strip()
    return math.nan if text == "" else float(text)


def loadSweep(out_dir):
    """(keys [(key, [value texts])], sweep.json as a dict, rows). A row has `values` (the
    swept keys' value texts), the identity, each metric as a float (NaN when empty), `error`
    and `flight`. Raises SweepInputError."""
    meta_path = os.path.join(out_dir, "sweep.json")
    try:
        with open(meta_path, encoding="utf-8") as f:
            meta = json.load(f)
        keys = [(p["key"], [str(v) for v in p["values"]]) for p in meta["parameters"]]
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise SweepInputError(f"{meta_path}: {e} (run `trustfly sweep SWEEP.yaml --out DIR` "
                              "first)") from None
    path = os.path.join(out_dir, "results.csv")
    if not os.path.isfile(path):
        raise SweepInputError(f"{path}: not found")
    rows = []
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.DictReader(f)
        header = reader.fieldnames or []
        required = [k for k, _ in keys] + IDENTITY + FIGURE_METRICS + ["reached_goal",
                                                                       "collisions", "error"]
        missing = [c for c in required if c not in header]
        if missing:
            raise SweepInputError(f"{path}: missing columns {', '.join(missing)}")
        metrics = sorted(set(FIGURE_METRICS + ["reached_goal", "collisions"]))
        for line_no, raw in enumerate(reader, start=2):
            try:
                row = {"values": tuple(raw[k] for k, _ in keys), "forest": raw["forest"],
                       "method": raw["method"], "pilot": int(_number(raw["pilot"])),
                       "seed": int(_number(raw["seed"])),
                       "pilot_style": raw["pilot_style"] or rd.DEFAULT_PILOT_STYLE,
                       "pilot_trust_coupling": (_number(raw["pilot_trust_coupling"])
                                                if raw["pilot_trust_coupling"]
                                                else rd.DEFAULT_TRUST_COUPLING),
                       "error": (raw["error"] or "").strip(), "flight": raw.get("flight", "")}
                for m in metrics:
                    row[m] = _number(raw[m])
            except (TypeError, ValueError) as e:
                raise SweepInputError(f"{path}:{line_no}: {e}") from None
            rows.append(row)
    if not rows:
        raise SweepInputError(f"{path}: no flights")
    return keys, meta, rows


def meanCi(values):
    """(mean, bootstrap 95 % CI low, high, n) of the finite values: report_stats' paired
    bootstrap against zeros, whose mean difference is the mean itself."""
    v = [x for x in values if math.isfinite(x)]
    if not v:
        return math.nan, math.nan, math.nan, 0
    low, high, _, _ = rs.bootstrapPaired(v, [0.0] * len(v))
    return sum(v) / len(v), low, high, len(v)


def pairedEffect(rows):
    """{metric: (mean difference, boot low, boot high, pairs)}, trust-aware - trust-unaware over
    the rows' pairs (same pilot, seed, style, coupling and swept values)."""
    by = {}
    for r in rows:
        subject = (r["values"], r["forest"], r["pilot"], r["seed"], r["pilot_style"],
                   r["pilot_trust_coupling"])
        by.setdefault(subject, {})[r["method"]] = r
    pairs = [p for p in by.values() if all(m in p for m in rd.METHODS)]
    out = {}
    for metric in FIGURE_METRICS:
        aware = [p["trust-aware"][metric] for p in pairs]
        unaware = [p["trust-unaware"][metric] for p in pairs]
        keep = [(a, u) for a, u in zip(aware, unaware) if math.isfinite(a) and math.isfinite(u)]
        if not keep:
            out[metric] = (math.nan, math.nan, math.nan, 0)
            continue
        low, high, _, _ = rs.bootstrapPaired([a for a, _ in keep], [u for _, u in keep])
        mean = sum(a - u for a, u in keep) / len(keep)
        out[metric] = (mean, low, high, len(keep))
    return out


def fmtCi(mean, low, high, spec):
    if not math.isfinite(mean):
        return "n/a"
    if not (math.isfinite(low) and math.isfinite(high)) or low == high:
        return er.fmtNum(mean, spec)
    return f"{er.fmtNum(mean, spec)} [{er.fmtNum(low, spec)}, {er.fmtNum(high, spec)}]"


def _ordered(present, order):
    return [x for x in order if x in present] + sorted(set(present) - set(order))


def _headers(keys, extra):
    cols = [k for k, _ in keys] + extra
    return ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]


def flightsTable(keys, rows, forests, methods):
    lines = _headers(keys, ["forest", "method", "flights", "goal", "collisions"] +
                     [er.METRIC_INFO[m][0] for m in TABLE_METRICS])
    combos = list(dict.fromkeys(r["values"] for r in rows))
    for combo in combos:
        for forest in forests:
            for method in methods:
                group = [r for r in rows if r["values"] == combo and r["forest"] == forest and
                         r["method"] == method and not r["error"]]
                if not group:
                    continue
                goal = sum(1 for r in group if r["reached_goal"] == 1)
                collisions = sum(int(r["collisions"]) for r in group
                                 if math.isfinite(r["collisions"]))
                cells = list(combo) + [forest, method, str(len(group)), f"{goal}/{len(group)}",
                                       str(collisions)]
                for m in TABLE_METRICS:
                    mean, low, high, _ = meanCi([r[m] for r in group])
                    cells.append(fmtCi(mean, low, high, er.METRIC_INFO[m][1]))
                lines.append("| " + " | ".join(cells) + " |")
    return lines


def effectTable(keys, rows, forests):
    lines = _headers(keys, ["forest", "pairs"] + [er.METRIC_INFO[m][0] for m in TABLE_METRICS])
    for combo in dict.fromkeys(r["values"] for r in rows):
        for forest in forests:
            group = [r for r in rows if r["values"] == combo and r["forest"] == forest and
                     not r["error"]]
            effect = pairedEffect(group)
            n = max(effect[m][3] for m in TABLE_METRICS)
            if n == 0:
                continue
            cells = list(combo) + [forest, str(n)]
            for m in TABLE_METRICS:
                mean, low, high, _ = effect[m]
                spec = er.diffSpec(m)
                if not math.isfinite(mean):
                    cells.append("n/a")
                elif not (math.isfinite(low) and math.isfinite(high)) or low == high:
                    cells.append(f"{mean:+{spec}}")  # one pair: no interval
                else:
                    cells.append(f"{mean:+{spec}} {er.fmtInterval(low, high, spec)}")
            lines.append("| " + " | ".join(cells) + " |")
    return lines


def figureName(metric, key):
    return f"{metric}_vs_{re.sub(r'[^A-Za-z0-9._-]', '_', key)}.png"


def _positions(values):
    """x positions of a key's values: the numbers themselves when every value is a number,
    else 0, 1, ... in the sweep file's order (returns positions, numeric)."""
    try:
        if any(v.lower() in ("true", "false") for v in values):
            raise ValueError
        xs = [float(v) for v in values]
        if all(math.isfinite(x) for x in xs):
            return xs, True
    except ValueError:
        pass
    return [float(i) for i in range(len(values))], False


def _errorbar(ax, x, stats, **kw):
    """Means with bootstrap CI error bars; points with n = 0 left out."""
    import numpy as np
    pts = [(xi, m, lo, hi) for xi, (m, lo, hi, n) in zip(x, stats) if n > 0 and math.isfinite(m)]
    if not pts:
        return False
    xs, ys, lows, highs = (np.asarray(v, dtype=float) for v in zip(*pts))
    err = np.vstack([np.where(np.isfinite(lows), ys - lows, 0.0),
                     np.where(np.isfinite(highs), highs - ys, 0.0)])
    ax.errorbar(xs, ys, yerr=np.clip(err, 0.0, None), capsize=4, marker="o", ms=5, lw=1.6, **kw)
    return True


def plotMetricVsKey(path, metric, key, values, rows, forests, methods, pooled):
    """One figure: the metric per method and density against the key (left) and, with both
    methods, the method effect per density (right)."""
    import matplotlib.pyplot as plt
    import report_figures as rf
    xs, _ = _positions(values)
    span = (max(xs) - min(xs)) if len(xs) > 1 else 1.0
    ki = [k for k, _ in pooled["keys"]].index(key)
    both = all(m in methods for m in rd.METHODS)
    fig, axes = plt.subplots(1, 2 if both else 1, figsize=(12.5 if both else 7.0, 4.4),
                             squeeze=False)
    axes = axes[0]
    label, spec = er.METRIC_INFO[metric]
    line_styles = ["-", "--", ":"]
    lines = [(f, m) for f in forests for m in methods]
    dodge = 0.015 * span
    drawn = False
    for j, (forest, method) in enumerate(lines):
        stats = []
        for v in values:
            group = [r for r in rows if r["values"][ki] == v and r["forest"] == forest and
                     r["method"] == method and not r["error"]]
            stats.append(meanCi([r[metric] for r in group]))
        offset = (j - 0.5 * (len(lines) - 1)) * dodge
        drawn |= _errorbar(axes[0], [x + offset for x in xs], stats,
                           color=rf.METHOD_COLORS.get(method, "k"),
                           ls=line_styles[forests.index(forest) % len(line_styles)],
                           label=f"{rd.METHOD_LABELS.get(method, method)}, {forest}")
    axes[0].set_ylabel(label)
    axes[0].set_title(f"{label}: mean over flights", fontsize=10)
    if both:
        for j, forest in enumerate(forests):
            stats = []
            for v in values:
                group = [r for r in rows if r["values"][ki] == v and r["forest"] == forest and
                         not r["error"]]
                stats.append(pairedEffect(group)[metric])
            offset = (j - 0.5 * (len(forests) - 1)) * dodge
            drawn |= _errorbar(axes[1], [x + offset for x in xs], stats,
                               color=rf.FOREST_COLORS.get(forest, None), label=forest)
        axes[1].axhline(0.0, color="k", lw=0.8)
        axes[1].set_ylabel(f"{label}: aware − unaware")
        axes[1].set_title("Method effect: mean paired difference", fontsize=10)
    for ax in axes:
        ax.set_xticks(xs)
        ax.set_xticklabels(values)
        ax.set_xlabel(key)
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8, loc="best")
    note = "error bars: bootstrap 95 % CI"
    if pooled["text"]:
        note += "; pooled over " + pooled["text"]
    if not drawn:
        note = "no flight with this metric"
    fig.suptitle(f"{label} vs {key} ({note})", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=rf.DPI)
    plt.close(fig)


def pooledText(keys, rows, key):
    """What a figure against `key` pools over: the other swept keys, styles, couplings."""
    parts = [k for k, _ in keys if k != key]
    styles = {r["pilot_style"] for r in rows}
    couplings = {r["pilot_trust_coupling"] for r in rows}
    if len(styles) > 1:
        parts.append("pilot styles")
    if len(couplings) > 1:
        parts.append("pilot trust couplings")
    return ", ".join(parts)


def buildMarkdown(keys, meta, rows, figures):
    forests = _ordered({r["forest"] for r in rows}, rd.FORESTS)
    methods = _ordered({r["method"] for r in rows}, list(reversed(rd.METHODS)))
    failed = [r for r in rows if r["error"]]
    factors = meta.get("factors", {})
    lines = [f"# Sweep `{meta.get('name', '?')}`", ""]
    if meta.get("description"):
        lines += [meta["description"], ""]
    swept = "; ".join(f"`{k}` ∈ {{{', '.join(v)}}}" for k, v in keys)
    lines += [f"Swept: {swept}."]
    if meta.get("set"):
        lines += ["Set for every flight: " +
                  ", ".join(f"`{k}` = {v}" for k, v in meta["set"].items()) + "."]
    lines += [f"Grid: forests {', '.join(factors.get('forests', forests))}; pilots "
              f"{', '.join(str(p) for p in factors.get('pilots', []))}; "
              f"{factors.get('seeds_per_pilot', 1)} seed(s) per pilot; styles "
              f"{', '.join(factors.get('pilot_styles', []))}; couplings "
              f"{', '.join(format(c, 'g') for c in factors.get('pilot_trust_couplings', []))}; "
              f"methods {', '.join(factors.get('methods', methods))}"
              + (f"; goal line x = {factors['goal_x_m']:g} m" if factors.get("goal_x_m") else "")
              + ".",
              f"{len(rows)} flights ({meta.get('flown', '?')} flown, {meta.get('cached', '?')} "
              f"from the cache, {len(failed)} failed).", "",
              "## Flights", "",
              "Mean over the flights that flew [bootstrap 95 % CI].", ""]
    lines += flightsTable(keys, rows, forests, methods)
    if all(m in methods for m in rd.METHODS):
        lines += ["", "## Method effect", "",
                  "Trust-aware − trust-unaware: mean paired difference over the pilot/seed "
                  "pairs [bootstrap 95 % CI].", ""]
        lines += effectTable(keys, rows, forests)
    if failed:
        lines += ["", "## Failed flights", ""]
        lines += [f"- `{r['flight']}`: {r['error']}" for r in failed]
    if figures:
        lines += ["", "## Figures", ""]
        lines += [f"- `figures/{name}`" for name in figures]
    lines += ["", f"Bootstrap: percentile, {rs.BOOTSTRAP_RESAMPLES} resamples of the flights "
              f"(of the pairs for the method effect), seed {rs.BOOTSTRAP_SEED}; a single flight "
              "or pair shows no interval.", ""]
    return "\n".join(lines)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("out_dir", help="the output folder of `trustfly sweep`")
    p.add_argument("--no-figures", action="store_true", help="write sweep.md only")
    args = p.parse_args(argv)
    try:
        keys, meta, rows = loadSweep(args.out_dir)
    except SweepInputError as e:
        print(f"sweep_report: {e}", file=sys.stderr)
        return 2
    figures = []
    if not args.no_figures:
        fig_dir = os.path.join(args.out_dir, "figures")
        os.makedirs(fig_dir, exist_ok=True)
        forests = _ordered({r["forest"] for r in rows}, rd.FORESTS)
        methods = _ordered({r["method"] for r in rows}, list(reversed(rd.METHODS)))
        for key, values in keys:
            pooled = {"keys": keys, "text": pooledText(keys, rows, key)}
            for metric in FIGURE_METRICS:
                name = figureName(metric, key)
                plotMetricVsKey(os.path.join(fig_dir, name), metric, key, values, rows, forests,
                                methods, pooled)
                figures.append(name)
    with open(os.path.join(args.out_dir, "sweep.md"), "w", encoding="utf-8") as f:
        f.write(buildMarkdown(keys, meta, rows, figures))
    return 0


if __name__ == "__main__":
    sys.exit(main())
