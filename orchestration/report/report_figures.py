"""Figures of the experiment report (paper Figs. 4-6, the coupling sensitivity) and of a
single flight.

Matplotlib with the Agg backend only: the report runs headless (CI, containers, ssh).
Every function writes one PNG and returns nothing; inputs are the arrays of report_data.
"""
import math
import warnings

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection, PatchCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

import report_data as rd  # noqa: E402

METHOD_COLORS = {"trust-aware": "tab:blue", "trust-unaware": "tab:orange"}
FOREST_COLORS = {"sparse": "tab:green", "medium": "tab:purple", "dense": "tab:red"}
STYLE_LINESTYLES = ["-", "--", ":", "-."]
TREE_CMAP = "YlGn"
DPI = 110


def _heightNorm(tree_sets):
    heights = np.concatenate([t[:, 3] for t in tree_sets if t is not None and t.size] or
                             [np.array([3.0, 6.0])])
    lo, hi = float(np.min(heights)), float(np.max(heights))
    if hi - lo < 1e-6:
        lo, hi = lo - 0.5, hi + 0.5
    return matplotlib.colors.Normalize(vmin=lo, vmax=hi)


def _drawForest2d(ax, trees, norm):
    """Trees as filled circles of their true radius, coloured by height (paper Fig. 5)."""
    ax.set_xlim(0.0, rd.WORLD_LENGTH_M)
    ax.set_ylim(-rd.WORLD_HALF_WIDTH_M, rd.WORLD_HALF_WIDTH_M)
    ax.set_aspect("equal")
    ax.axvspan(0.0, rd.START_ZONE_X_M, color="0.93", zorder=0)
    ax.axvspan(rd.GOAL_ZONE_X_M, rd.WORLD_LENGTH_M, color="0.93", zorder=0)
    if trees is None or not trees.size:
        return
    patches = [Circle((x, y), r) for x, y, r in trees[:, :3]]
    coll = PatchCollection(patches, cmap=TREE_CMAP, norm=norm, edgecolor="0.3", linewidth=0.3,
                           zorder=1)
    coll.set_array(trees[:, 3])
    ax.add_collection(coll)


def _treeColorbar(fig, axes, norm):
    sm = matplotlib.cm.ScalarMappable(norm=norm, cmap=TREE_CMAP)
    fig.colorbar(sm, ax=axes, label="tree height (m)", fraction=0.025, pad=0.01)


def _markStartEnd(ax, tl, color):
    ax.plot(tl["x_m"][0], tl["y_m"][0], "o", color="limegreen", mec="k", ms=6, zorder=4)
    ax.plot(tl["x_m"][-1], tl["y_m"][-1], "o", color="red", mec="k", ms=6, zorder=4)


def plotTrajectories(path, forest_name, panels):
    """Top-down trajectories of both methods over the forest (paper Fig. 5).

    panels: list of (title, trees or None, [(method, pilot, timeline), ...]); one axes each.
    """
    n = max(1, len(panels))
    fig, axes = plt.subplots(n, 1, figsize=(12, 3.0 * n + 0.7), squeeze=False,
                             layout="constrained")
    axes = axes[:, 0]
    norm = _heightNorm([p[1] for p in panels])
    for ax, (title, trees, flights) in zip(axes, panels):
        _drawForest2d(ax, trees, norm)
        seen = set()
        for method, _pilot, tl in flights:
            label = rd.METHOD_LABELS.get(method, method) if method not in seen else None
            seen.add(method)
            ax.plot(tl["x_m"], tl["y_m"], color=METHOD_COLORS.get(method, "k"), lw=1.4,
                    alpha=0.9, label=label, zorder=3)
            _markStartEnd(ax, tl, METHOD_COLORS.get(method, "k"))
        ax.set_title(title, fontsize=10)
        ax.set_ylabel("y (m)")
        if seen:
            ax.legend(loc="upper right", fontsize=8, framealpha=0.9)
    axes[-1].set_xlabel("x (m)")
    _treeColorbar(fig, list(axes), norm)
    counts = {len(p[1]) for p in panels if p[1] is not None}
    trees_text = (f"{counts.pop()} trees" if len(counts) == 1 else
                  f"{rd.TREE_COUNTS.get(forest_name, '?')} trees nominal")
    fig.suptitle(f"{forest_name.capitalize()} forest ({trees_text}): trust-aware vs "
                 "trust-unaware; green = start, red = end", fontsize=11)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def _cylinderPolys(trees, segments=12):
    """Side quads of each tree cylinder, for one Poly3DCollection (far faster than surfaces)."""
    polys, heights = [], []
    ang = np.linspace(0.0, 2.0 * math.pi, segments + 1)
    for x, y, r, h in trees:
        cx, cy = x + r * np.cos(ang), y + r * np.sin(ang)
        for i in range(segments):
            polys.append([(cx[i], cy[i], 0.0), (cx[i + 1], cy[i + 1], 0.0),
                          (cx[i + 1], cy[i + 1], h), (cx[i], cy[i], h)])
            heights.append(h)
    return polys, np.asarray(heights)


def plot3d(path, title, trees, flights):
    """3-D view of the forest and both methods' trajectories (paper Fig. 6).

    flights: [(method, pilot, timeline), ...].
    """
    fig = plt.figure(figsize=(12, 5.2))
    # computed_zorder=False: draw the trajectories over the trees, else mplot3d's per-artist
    # depth sort hides them behind the (single) tree collection.
    ax = fig.add_axes((0.0, 0.0, 0.9, 1.0), projection="3d", computed_zorder=False)
    norm = _heightNorm([trees])
    z_top = rd.WORLD_HEIGHT_M
    if trees is not None and trees.size:
        polys, heights = _cylinderPolys(trees)
        coll = Poly3DCollection(polys, cmap=TREE_CMAP, norm=norm, edgecolor="none", alpha=0.45,
                                zorder=1)
        coll.set_array(heights)
        ax.add_collection3d(coll)
        z_top = max(z_top, float(trees[:, 3].max()))
    seen = set()
    for method, _pilot, tl in flights:
        label = rd.METHOD_LABELS.get(method, method) if method not in seen else None
        seen.add(method)
        ax.plot(tl["x_m"], tl["y_m"], tl["z_m"], color=METHOD_COLORS.get(method, "k"), lw=1.8,
                label=label, zorder=5)
        ax.scatter([tl["x_m"][0]], [tl["y_m"][0]], [tl["z_m"][0]], color="limegreen", s=25,
                   zorder=6)
        ax.scatter([tl["x_m"][-1]], [tl["y_m"][-1]], [tl["z_m"][-1]], color="red", s=25,
                   zorder=6)
    ax.set_xlim(0.0, rd.WORLD_LENGTH_M)
    ax.set_ylim(-rd.WORLD_HALF_WIDTH_M, rd.WORLD_HALF_WIDTH_M)
    ax.set_zlim(0.0, z_top)
    # Not to scale in z (a 70 m x 20 m x 6 m box is a flat slab); y and x are to scale.
    ax.set_box_aspect((3.5, 1.0, 0.8), zoom=1.35)
    ax.set_yticks([-10.0, 0.0, 10.0])
    ax.set_zticks(np.arange(0.0, z_top + 0.1, 1.5 if z_top > 3.5 else 1.0))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.view_init(elev=28, azim=-70)
    if seen:
        ax.legend(loc="upper left", bbox_to_anchor=(0.03, 0.88), bbox_transform=fig.transFigure,
                  fontsize=8)
    cax = fig.add_axes((0.91, 0.25, 0.015, 0.5))
    fig.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap=TREE_CMAP), cax=cax,
                 label="tree height (m)")
    fig.text(0.5, 0.93, title + " (z exaggerated)", ha="center", fontsize=10)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def plotWeightCurves(path, params, source):
    """lambda_t(T) and lambda_o(T) for T in [0, 1.2], thresholds marked (paper Fig. 4)."""
    trust = np.linspace(0.0, 1.2, 481)
    fig, (ax_t, ax_o) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for ax, values, name, color in ((ax_t, rd.lambdaT(trust, params), r"$\lambda_t$ (time)",
                                     "tab:blue"), (ax_o, rd.lambdaO(trust, params),
                                                   r"$\lambda_o$ (obstacle)", "tab:red")):
        ax.plot(trust, values, color=color, lw=2)
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
        ax.axvspan(0.0, params["T_L"], color="tab:red", alpha=0.06)
        ax.axvspan(params["T_H"], 1.2, color="tab:green", alpha=0.06)
        for value, label in ((params["T_L"], "$T_L$"), (params["T_H"], "$T_H$")):
            ax.axvline(value, color="k", ls="--", lw=1)
            ax.annotate(f"{label} = {value:g}", (value, 1.0), xycoords=("data", "axes fraction"),
                        xytext=(3, -12), textcoords="offset points", fontsize=8)
    ax_o.set_xlabel("trust T")
    ax_o.set_xlim(0.0, 1.2)
    p = params
    fig.suptitle("Trust-aware weight adjustment, eqs. (37)-(38)", fontsize=11)
    caption = (f"$\\lambda_{{t0}}$={p['lambda_t0']:g}, $\\Lambda_t$={p['Lambda_t']:g}, "
               f"$k_1$={p['k1']:g}; $\\lambda_{{o0}}$={p['lambda_o0']:g}, "
               f"$\\Lambda_o$={p['Lambda_o']:g}, $k_2$={p['k2']:g}; "
               f"$T_L$={p['T_L']:g}, $T_H$={p['T_H']:g}\nparameters from: {source}")
    fig.text(0.01, 0.01, caption, fontsize=7, va="bottom")
    fig.tight_layout(rect=(0, 0.07, 1, 0.96))
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def plotTrustOverTime(path, forest_name, series, dt_s=0.05):
    """System trust vs time per method: mean over pilots and a +-1 std band.

    series: {method: [timeline, ...]}. Each flight's time starts at 0; the mean at time t is
    over the flights still flying at t (their count drops as pilots reach the goal).
    """
    fig, ax = plt.subplots(figsize=(9, 4.2))
    for method in rd.METHODS + [m for m in series if m not in rd.METHODS]:
        tls = [tl for tl in series.get(method, []) if "trust" in tl and tl["t_s"].size >= 2]
        if not tls:
            continue
        t_end = max(float(tl["t_s"][-1] - tl["t_s"][0]) for tl in tls)
        grid = np.arange(0.0, t_end + 0.5 * dt_s, dt_s)
        stack = np.full((len(tls), grid.size), np.nan)
        for i, tl in enumerate(tls):
            t = tl["t_s"] - tl["t_s"][0]
            ok = np.isfinite(tl["trust"])
            if ok.sum() < 2:
                continue
            inside = grid <= t[-1]
            stack[i, inside] = np.interp(grid[inside], t[ok], tl["trust"][ok])
        count = np.sum(np.isfinite(stack), axis=0)
        valid = count > 0
        with warnings.catch_warnings():  # all-NaN columns past the last landing
            warnings.simplefilter("ignore", RuntimeWarning)
            mean = np.nanmean(stack, axis=0)
            std = np.nanstd(stack, axis=0)
        color = METHOD_COLORS.get(method, "k")
        ax.plot(grid[valid], mean[valid], color=color, lw=2,
                label=f"{rd.METHOD_LABELS.get(method, method)} (n = {len(tls)})")
        band = count > 1
        ax.fill_between(grid[band], (mean - std)[band], (mean + std)[band], color=color,
                        alpha=0.2, lw=0)
    ax.set_xlabel("time since start (s)")
    ax.set_ylabel("system trust estimate T")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower left", fontsize=8)
    ax.set_title(f"{forest_name.capitalize()} forest: trust over time, mean and +-1 std over "
                 "pilots (mean over the flights still airborne)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def plotSensitivity(path, metric_label, lines, styles):
    """Method effect (mean paired difference aware - unaware) against the pilot's trust
    coupling, bootstrap 95 % CI as error bars; one line per density (colour) and pilot style
    (line style).

    lines: [{"label", "forest", "style", "x": couplings, "y": mean differences,
             "low", "high": CI bounds}, ...]; styles: the styles in legend order.
    """
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    xs = sorted({float(x) for line in lines for x in line["x"]})
    span = (xs[-1] - xs[0]) if len(xs) > 1 else 1.0
    # Dodge the lines sideways so that error bars at the same coupling do not overlap.
    dodge = 0.012 * span
    offsets = [(i - 0.5 * (len(lines) - 1)) * dodge for i in range(len(lines))]
    drawn = 0
    for line, offset in zip(lines, offsets):
        y = np.asarray(line["y"], dtype=float)
        ok = np.isfinite(y)  # a cell without the metric (n = 0) is left out
        if not ok.any():
            continue
        drawn += 1
        x = np.asarray(line["x"], dtype=float)[ok] + offset
        y = y[ok]
        low = np.asarray(line["low"], dtype=float)[ok]
        high = np.asarray(line["high"], dtype=float)[ok]
        err = np.vstack([np.where(np.isfinite(low), y - low, 0.0),
                         np.where(np.isfinite(high), high - y, 0.0)])
        style_index = styles.index(line["style"]) if line["style"] in styles else 0
        ax.errorbar(x, y, yerr=np.clip(np.nan_to_num(err), 0.0, None), capsize=4, marker="o",
                    ms=5, lw=1.6, color=FOREST_COLORS.get(line["forest"], None),
                    ls=STYLE_LINESTYLES[style_index % len(STYLE_LINESTYLES)],
                    label=line["label"])
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xticks(xs)
    ax.set_xticklabels([format(x, "g") for x in xs])
    ax.set_xlabel("pilot trust coupling (0 = the pilot's tolerances ignore its own trust)")
    ax.set_ylabel(f"{metric_label}: aware − unaware")
    ax.grid(alpha=0.3)
    if drawn:
        ax.legend(fontsize=8, loc="best")
    else:
        ax.text(0.5, 0.5, "not recorded in flights.csv", transform=ax.transAxes, ha="center",
                va="center", color="0.4")
    ax.set_title(f"Method effect on {metric_label} vs trust coupling\n(mean paired "
                 "difference over pilot/seed pairs, bootstrap 95 % CI)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def plotFlight(path, timeline, trees, metrics=None, color_by="speed"):
    """One flight top-down over its forest, coloured by speed or trust; collisions marked."""
    tl = timeline
    if color_by == "trust" and "trust" in tl:
        values, label = tl["trust"], "system trust T"
    elif all(k in tl for k in ("vx_mps", "vy_mps", "vz_mps")):
        values = np.sqrt(tl["vx_mps"]**2 + tl["vy_mps"]**2 + tl["vz_mps"]**2)
        label = "speed (m/s)"
    else:
        values, label = np.zeros_like(tl["x_m"]), "(no velocity columns)"
    fig, ax = plt.subplots(figsize=(12, 4.2))
    norm = _heightNorm([trees])
    _drawForest2d(ax, trees, norm)
    pts = np.column_stack([tl["x_m"], tl["y_m"]])
    if len(pts) >= 2:
        segments = np.stack([pts[:-1], pts[1:]], axis=1)
        seg_values = 0.5 * (values[:-1] + values[1:])
        finite = np.isfinite(seg_values)
        vmin = float(np.min(seg_values[finite])) if finite.any() else 0.0
        vmax = float(np.max(seg_values[finite])) if finite.any() else 1.0
        lc = LineCollection(segments, cmap="plasma", norm=plt.Normalize(vmin, max(vmax, vmin +
                                                                                  1e-6)),
                            linewidth=2.2, zorder=3)
        lc.set_array(seg_values)
        ax.add_collection(lc)
        fig.colorbar(lc, ax=ax, label=label, fraction=0.025, pad=0.01)
    if len(pts):
        ax.plot(*pts[0], "o", color="limegreen", mec="k", ms=8, zorder=5, label="start")
        ax.plot(*pts[-1], "o", color="red", mec="k", ms=8, zorder=5, label="end")
    ax.axvline(rd.WORLD_LENGTH_M, color="k", lw=1)
    ax.axvline(rd.GOAL_ZONE_X_M, color="k", ls=":", lw=1, label="goal zone")
    if "collisions" in tl and tl["collisions"].size:
        c = np.nan_to_num(tl["collisions"], nan=0.0)
        hit = np.flatnonzero(np.diff(np.concatenate([[0.0], c])) > 0)
        if hit.size:
            ax.plot(tl["x_m"][hit], tl["y_m"][hit], "X", color="crimson", mec="k", ms=10,
                    zorder=6, label=f"collision ({hit.size})")
    ax.legend(loc="upper left", fontsize=8, framealpha=0.9)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    title = "flight"
    if metrics:
        title = (f"{metrics.get('forest', '?')} forest, {metrics.get('method', '?')}, pilot "
                 f"{metrics.get('pilot', '?')}, seed {metrics.get('seed', '?')}: "
                 f"goal {'reached' if metrics.get('reached_goal') else 'NOT reached'}, "
                 f"{metrics.get('collisions', '?')} collisions, "
                 f"{_fmt(metrics.get('duration_s'), '.1f')} s, "
                 f"{_fmt(metrics.get('distance_m'), '.1f')} m, "
                 f"{metrics.get('num_inputs', '?')} inputs")
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def _fmt(value, spec):
    try:
        return format(float(value), spec)
    except (TypeError, ValueError):
        return "?"
