"""Readers for the mission runner's outputs (the contract of issue 8) and the planner config.

    OUT/flights.csv                          one row per flight (FLIGHT_COLUMNS)
    OUT/flights/<forest>_<method>_p<pilot>/  metrics.json, timeline.csv (20 Hz), forest.csv
    services/planner/config/planner.yaml     trust_weights section, eqs. (37)-(38)

Readers raise ReportInputError with a message naming the file and what is wrong; missing
optional files (timelines, forests) return None so the report can skip what needs them.
"""
import csv
import json
import math
import os

import numpy as np

FLIGHT_COLUMNS = [
    "forest", "method", "pilot", "seed", "reached_goal", "collisions", "distance_m", "duration_s",
    "avg_velocity_mps", "jerk_integral", "num_inputs", "avg_trust", "min_clearance_m",
    "planner_cycle_ms_p50", "planner_cycle_ms_p99"
]
INT_COLUMNS = {"pilot", "seed", "reached_goal", "collisions", "num_inputs"}
STRING_COLUMNS = {"forest", "method"}

TIMELINE_COLUMNS = [
    "t_s", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps", "yaw_rad", "cmd_vx_mps",
    "cmd_wz_radps", "cmd_vz_mps", "input_count", "trust", "pilot_trust", "lambda_t", "lambda_o",
    "planner_ms", "clearance_m", "collisions", "failsafe"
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


def flightDirName(forest, method, pilot):
    return f"{forest}_{method}_p{int(pilot)}"


def _toFloat(text):
    text = (text or "").strip()
    if text == "":
        return math.nan
    return float(text)  # accepts nan / inf spellings


def loadFlights(path):
    """Rows of flights.csv as dicts (ints/floats converted). Raises ReportInputError."""
    if not os.path.isfile(path):
        raise ReportInputError(f"{path}: not found (run `trustfly experiment --out DIR` first)")
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        header = reader.fieldnames or []
        missing = [c for c in FLIGHT_COLUMNS if c not in header]
        if header and missing:
            raise ReportInputError(f"{path}: missing columns {', '.join(missing)}")
        rows = []
        for line_no, raw in enumerate(reader, start=2):
            row = {}
            try:
                for col in FLIGHT_COLUMNS:
                    value = raw[col]
                    if col in STRING_COLUMNS:
                        row[col] = value.strip()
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
    """timeline.csv as {column: numpy array}, or None if the file does not exist."""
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
