"""Readers for the mission runner's outputs and the planner config.

    OUT/flights.csv                        one row per flight (FLIGHT_COLUMNS)
    OUT/flights/<flightDirName(...)>/      metrics.json, timeline.csv (20 Hz), forest.csv
    services/planner/config/planner.yaml   trust_weights section, eqs. (37)-(38)

A flight is identified by (forest, method, pilot, seed, pilot_style, pilot_trust_coupling);
its folder is `<forest>_<method>_p<pilot>_s<seed>`, plus `_<style>` when the pilot style is not
"gap" and `_c<coupling>` when the coupling is not 1 (flightDirName).

flights.csv must have the REQUIRED_FLIGHT_COLUMNS; the OPTIONAL_FLIGHT_COLUMNS (pilot identity
and diagnostics) may be absent: then they read as their default (pilot_style "gap",
pilot_trust_coupling 1.0) or NaN. Readers raise ReportInputError with a message naming the file
and what is wrong; missing optional files (timelines, forests) return None so the report can
skip what needs them.
"""
import csv
import json
import math
import os

import numpy as np

REQUIRED_FLIGHT_COLUMNS = [
    "forest", "method", "pilot", "seed", "reached_goal", "collisions", "distance_m", "duration_s",
    "avg_velocity_mps", "jerk_integral", "num_inputs", "avg_trust", "min_clearance_m",
    "planner_cycle_ms_p50", "planner_cycle_ms_p99"
]
# The synthetic pilot's behaviour: its style and how strongly its tolerances follow its own
# trust (0 = they ignore it).
IDENTITY_COLUMNS = ["pilot_style", "pilot_trust_coupling"]
# Per-flight diagnostics of the trust model and the optimiser (time or cycle averages):
#   avg_safety, avg_visibility, avg_performance, avg_capability  trust factors S, F, P, C
#   avg_pilot_trust                the synthetic pilot's own trust
#   avg_lambda_t, avg_lambda_o     the trust-dependent weights, eqs. (37)-(38)
#   lambda_o_coverage              (p95 - p5 of lambda_o over the planning cycles) / Lambda_o;
#                                  0 for trust-unaware
#   avg_safety_distance_m          the optimiser's obstacle threshold Xi_thr
#   avg_trust_spread               max - min predicted trust T(xi) among the evaluated
#                                  candidates; NaN for trust-unaware
#   trust_decided_share            share of planning cycles in which the trust term changed the
#                                  selected candidate; 0 for trust-unaware
#   obstacle_active_share          share of optimiser samples with the obstacle penalty active
#   avg_clearance_m, clearance_p10_m  the executed path's clearance to the trees
#   avg_intent_distance_m          Frechet distance of the chosen candidate to the pilot's own
#                                  primitive (how far assistance departs from the pilot's intent)
DIAGNOSTIC_COLUMNS = [
    "avg_pilot_trust", "avg_safety", "avg_visibility", "avg_performance", "avg_capability",
    "avg_lambda_t", "avg_lambda_o", "lambda_o_coverage", "avg_safety_distance_m",
    "avg_trust_spread", "trust_decided_share", "obstacle_active_share", "avg_clearance_m",
    "clearance_p10_m", "avg_intent_distance_m"
]
OPTIONAL_FLIGHT_COLUMNS = IDENTITY_COLUMNS + DIAGNOSTIC_COLUMNS
FLIGHT_COLUMNS = REQUIRED_FLIGHT_COLUMNS + OPTIONAL_FLIGHT_COLUMNS
# After FLIGHT_COLUMNS when some flight failed for good: `error`, empty for a flight that flew,
# else why it failed (the row then carries only the flight's identity: forest, method, pilot,
# seed, style, coupling). The report lists failed flights and leaves them out of every
# statistic.
ERROR_COLUMN = "error"
INT_COLUMNS = {"pilot", "seed", "reached_goal", "collisions", "num_inputs"}
# The identity of a flight: present in every row, failed or not.
KEY_COLUMNS = ["forest", "method", "pilot", "seed"]
STRING_COLUMNS = {"forest", "method", "pilot_style"}
# Value of an optional column that is absent or empty (others: NaN).
COLUMN_DEFAULTS = {"pilot_style": "gap", "pilot_trust_coupling": 1.0}
DEFAULT_PILOT_STYLE = "gap"
DEFAULT_TRUST_COUPLING = 1.0
PILOT_STYLES = ["gap", "assistive"]  # display order

TIMELINE_COLUMNS = [
    "t_s", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps", "yaw_rad", "cmd_vx_mps",
    "cmd_wz_radps", "cmd_vz_mps", "input_count", "trust", "pilot_trust", "lambda_t", "lambda_o",
    "planner_ms", "clearance_m", "collisions", "failsafe"
]
# Written after TIMELINE_COLUMNS by the mission runner; optional for reading.
TIMELINE_OPTIONAL_COLUMNS = [
    "safety", "visibility", "performance", "capability", "safety_distance_m", "trust_spread",
    "trust_decided", "obstacle_active_share", "intent_distance_m"
]
FOREST_COLUMNS = ["x_m", "y_m", "radius_m", "height_m"]

FORESTS = ["sparse", "medium", "dense"]  # display order
TREE_COUNTS = {"sparse": 50, "medium": 100, "dense": 200}  # SPEC 3.1, paper sec. 6.1
METHODS = ["trust-unaware", "trust-aware"]  # paper's row order in Table 3
METHOD_LABELS = {"trust-unaware": "Trust-unaware", "trust-aware": "Trust-aware"}

# World (SPEC 3.1, common/forest.hpp): x in [0, 70] m, y in [-10, 10] m, 3 m high.
WORLD_LENGTH_M = 70.0
WORLD_HALF_WIDTH_M = 10.0
WORLD_HEIGHT_M = 3.0
START_ZONE_X_M = 3.0
GOAL_ZONE_X_M = 67.0

DEFAULT_PLANNER_CONFIG = os.path.join(
    os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "services",
    "planner", "config", "planner.yaml")

# eqs. (37)-(38). T_L, T_H are the paper's (sec. 5.3); the paper gives no numbers for the
# lambdas and slopes, so these fall-backs are the values the planner ships with (SPEC 3.5:
# "a documented config value"), used only when planner.yaml cannot be read.
TRUST_WEIGHT_KEYS = {
    "lambda_t0": "time_weight_base",
    "Lambda_t": "time_weight_gain",
    "k1": "time_weight_slope",
    "lambda_o0": "obstacle_weight_base",
    "Lambda_o": "obstacle_weight_gain",
    "k2": "obstacle_weight_slope",
    "T_L": "trust_low",
    "T_H": "trust_high",
}
DEFAULT_TRUST_WEIGHTS = {
    "lambda_t0": 10.0,
    "Lambda_t": 20.0,
    "k1": 20.0,
    "lambda_o0": 10000.0,
    "Lambda_o": 30000.0,
    "k2": 20.0,
    "T_L": 0.6,
    "T_H": 0.9,
}


class ReportInputError(RuntimeError):
    """An input file is missing or malformed; the message names the file and the problem."""


def formatCoupling(coupling):
    """The coupling as written in folder names and tables: 1 -> "1", 0.5 -> "0.5"."""
    return format(float(coupling), "g")


def flightDirName(forest, method, pilot, seed, style=DEFAULT_PILOT_STYLE,
                  coupling=DEFAULT_TRUST_COUPLING):
    """`<forest>_<method>_p<pilot>_s<seed>[_<style>][_c<coupling>]`: the style when it is not
    "gap", the coupling when it is not 1."""
    name = f"{forest}_{method}_p{int(pilot)}_s{int(seed)}"
    if style != DEFAULT_PILOT_STYLE:
        name += f"_{style}"
    if float(coupling) != DEFAULT_TRUST_COUPLING:
        name += f"_c{formatCoupling(coupling)}"
    return name


def flightDirNameOf(row):
    """flightDirName of a flights.csv row (as loadFlights returns it)."""
    return flightDirName(row["forest"], row["method"], row["pilot"], row["seed"],
                         row["pilot_style"], row["pilot_trust_coupling"])


def findFlightDir(flights_dir, row):
    """The folder of a flight under OUT/flights. The short form `<forest>_<method>_p<pilot>` is
    also accepted for a flight with seed = pilot, style gap and coupling 1. Returns the
    flightDirName path when neither exists (its files then read as absent)."""
    path = os.path.join(flights_dir, flightDirNameOf(row))
    if os.path.isdir(path):
        return path
    if (row["seed"] == row["pilot"] and row["pilot_style"] == DEFAULT_PILOT_STYLE and
            float(row["pilot_trust_coupling"]) == DEFAULT_TRUST_COUPLING):
        short = os.path.join(flights_dir, f"{row['forest']}_{row['method']}_p{int(row['pilot'])}")
        if os.path.isdir(short):
            return short
    return path


def _toFloat(text):
    text = (text or "").strip()
    if text == "":
        return math.nan
    return float(text)  # accepts nan / inf spellings


def loadFlights(path):
    """Rows of flights.csv as dicts with every FLIGHT_COLUMNS key (ints/floats converted).

    Absent or empty optional columns read as COLUMN_DEFAULTS or NaN. Every row also has
    ERROR_COLUMN ("" when absent); a failed flight (non-empty error) has its empty metrics as
    NaN, integer ones too. Raises ReportInputError.
    """
    if not os.path.isfile(path):
        raise ReportInputError(f"{path}: not found (run `trustfly experiment --out DIR` first)")
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        header = [h.strip() for h in reader.fieldnames or []]
        reader.fieldnames = header
        missing = [c for c in REQUIRED_FLIGHT_COLUMNS if c not in header]
        if header and missing:
            raise ReportInputError(f"{path}: missing columns {', '.join(missing)}")
        rows = []
        for line_no, raw in enumerate(reader, start=2):
            row = {ERROR_COLUMN: (raw.get(ERROR_COLUMN) or "").strip()}
            failed = row[ERROR_COLUMN] != ""
            try:
                for col in FLIGHT_COLUMNS:
                    value = raw.get(col)
                    if col in COLUMN_DEFAULTS and (value is None or value.strip() == ""):
                        row[col] = COLUMN_DEFAULTS[col]
                    elif col in STRING_COLUMNS:
                        row[col] = (value or "").strip()
                    elif failed and col not in KEY_COLUMNS and (value or "").strip() == "":
                        row[col] = math.nan
                    elif col in INT_COLUMNS:
                        row[col] = int(round(_toFloat(value)))
                    else:
                        row[col] = _toFloat(value)
            except (TypeError, ValueError) as e:
                raise ReportInputError(f"{path}:{line_no}: column {col}: {e}") from None
            rows.append(row)
    return rows


def _loadColumns(path, required):
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header is None:
            raise ReportInputError(f"{path}: empty file")
        header = [h.strip() for h in header]
        missing = [c for c in required if c not in header]
        if missing:
            raise ReportInputError(f"{path}: missing columns {', '.join(missing)}")
        index = {name: i for i, name in enumerate(header)}
        values = [[] for _ in header]
        for line_no, raw in enumerate(reader, start=2):
            if not raw:
                continue
            if len(raw) != len(header):
                raise ReportInputError(
                    f"{path}:{line_no}: {len(raw)} fields, header has {len(header)}")
            try:
                for i, cell in enumerate(raw):
                    values[i].append(_toFloat(cell))
            except ValueError as e:
                raise ReportInputError(f"{path}:{line_no}: {e}") from None
    return {name: np.asarray(values[i], dtype=float) for name, i in index.items()}


def loadTimeline(path):
    """timeline.csv as {column: numpy array}, or None if the file does not exist.

    Only t_s, x_m, y_m, z_m are required; the other TIMELINE_COLUMNS and the
    TIMELINE_OPTIONAL_COLUMNS are present when the runner wrote them (check with `in`)."""
    if not os.path.isfile(path):
        return None
    return _loadColumns(path, ["t_s", "x_m", "y_m", "z_m"])


def loadForest(path):
    """forest.csv as an (N, 4) array [x_m, y_m, radius_m, height_m], or None if absent."""
    if not os.path.isfile(path):
        return None
    cols = _loadColumns(path, FOREST_COLUMNS)
    return np.column_stack([cols[c] for c in FOREST_COLUMNS]) if cols["x_m"].size else np.zeros(
        (0, 4))


def loadMetrics(path):
    """metrics.json as a dict, or None if absent."""
    if not os.path.isfile(path):
        return None
    try:
        with open(path) as f:
            return json.load(f)
    except json.JSONDecodeError as e:
        raise ReportInputError(f"{path}: {e}") from None


def loadTrustWeights(path=None):
    """(params, source) with params keyed as DEFAULT_TRUST_WEIGHTS.

    Reads `planner.trust_weights` (or a top-level `trust_weights`) of the planner YAML. Keys
    absent from the file fall back to DEFAULT_TRUST_WEIGHTS; `source` says which happened, for
    the figure caption. Needs python3-yaml; without it, the defaults are used and said so.
    """
    path = path or DEFAULT_PLANNER_CONFIG
    params = dict(DEFAULT_TRUST_WEIGHTS)
    if not os.path.isfile(path):
        return params, f"defaults (no planner config at {path})"
    try:
        import yaml  # python3-yaml (Debian)
    except ImportError:
        return params, "defaults (python3-yaml not importable)"
    try:
        with open(path) as f:
            doc = yaml.safe_load(f) or {}
    except yaml.YAMLError as e:
        return params, f"defaults ({os.path.basename(path)} unreadable: {e})"
    section = None
    if isinstance(doc.get("planner"), dict) and isinstance(doc["planner"].get("trust_weights"),
                                                           dict):
        section = doc["planner"]["trust_weights"]
    elif isinstance(doc.get("trust_weights"), dict):
        section = doc["trust_weights"]
    if section is None:
        return params, f"defaults (no trust_weights section in {path})"
    defaulted = []
    for name, key in TRUST_WEIGHT_KEYS.items():
        if key in section:
            params[name] = float(section[key])
        else:
            defaulted.append(key)
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    absolute = os.path.abspath(path)
    source = os.path.relpath(absolute, root) if absolute.startswith(root + os.sep) else path
    if defaulted:
        source += f" (defaults for {', '.join(defaulted)})"
    return params, source


def lambdaT(trust, p):
    """lambda_t(T) = lambda_t0 + Lambda_t / (1 + exp(-k1 (T - T_H))), eqs. (37)-(38)."""
    trust = np.asarray(trust, dtype=float)
    with np.errstate(over="ignore"):
        return p["lambda_t0"] + p["Lambda_t"] / (1.0 + np.exp(-p["k1"] * (trust - p["T_H"])))


def lambdaO(trust, p):
    """lambda_o(T) = lambda_o0 + Lambda_o / (1 + exp(k2 (T - T_L))), eqs. (37)-(38)."""
    trust = np.asarray(trust, dtype=float)
    with np.errstate(over="ignore"):  # exp overflow -> inf -> the limit lambda_o0, as intended
        return p["lambda_o0"] + p["Lambda_o"] / (1.0 + np.exp(p["k2"] * (trust - p["T_L"])))
