"""`trustfly sweep SWEEP.yaml`: batch flights over a grid of config values (docs/cluster.md,
"Sweeps").

    sweep = load_sweep(path)            # the file's schema (SweepError names the field)
    roots = check_configs(...)          # trustfly-mission --check-config per combination
    main(args, context)                 # validate, fly through the cache, write, report

A sweep file (the whole schema; every field but `parameters` is optional):

    name: trust_weight                  # default: the file name without .yaml
    description: free text
    parameters:                         # config key -> list of values; the grid is their product
      planner.selection.trust_weight: [0, 1, 2, 5, 10]
    set: {mission.timeout_s: 60}        # config key -> one value, for every flight
    forests: [sparse, medium, dense]    # default: all three
    pilots: 15                          # N: synthetic pilots 1..N, or a list [1, 4, 7] (1..15)
    seeds: 1                            # forests per pilot and density, as experiment --seeds K
    pilot_styles: [gap]                 # gap | assistive
    pilot_trust_couplings: [1]          # as experiment --couplings
    methods: [trust-aware, trust-unaware]
    goal_x_m: 0                         # trustfly-mission --goal-x (0: the forest's far end)

A config key is named from its file's top-level key (`planner.selection.trust_weight`,
`mission.timeout_s`, `pilots[0].cruise_speed_mps`). Before any flight, every combination of
the parameters (with `set`) goes through `trustfly-mission --check-config --set KEY=VALUE ...
--write-config DIR`, the loaders a flight uses: an unknown key, a wrong type or an
out-of-range value stops the sweep with exit code 2 and the binary's line naming the key. The
effective configuration it wrote (OUT/configs/<combination>/) is the --root of that
combination's flights; its files key the flight cache (orchestration/flights/cache.py) and
travel with each task (orchestration/flights/task.py), so Dask workers need no copy.
"""
import itertools
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from flights import runner  # noqa: E402

FIELDS = ["name", "description", "parameters", "set", "forests", "pilots", "seeds",
          "pilot_styles", "pilot_trust_couplings", "methods", "goal_x_m"]
FORESTS = ["sparse", "medium", "dense"]
PILOT_STYLES = ["gap", "assistive"]
METHODS = ["trust-aware", "trust-unaware"]
MAX_PILOT = 15
# A flight's identity, as in `trustfly experiment` (its grid tuples and flights.csv).
IDENTITY_KEYS = ["forest", "method", "pilot", "seed", "pilot_style", "pilot_trust_coupling"]
# Longest combination folder name; longer ones are named by a hash of their values.
MAX_TAG_CHARS = 120
CHECK_TIMEOUT_S = 60
# The sweep field behind each flight flag the binary checks (its error names the flag).
FLAG_FIELDS = {"--pilot-trust-coupling": "pilot_trust_couplings", "--pilot-style": "pilot_styles",
               "--goal-x": "goal_x_m", "--pilot": "pilots", "--forest": "forests",
               "--method": "methods"}


class SweepError(ValueError):
    """The sweep file or its values are wrong; the message names the field or config key."""


class Sweep:
    def __init__(self, path):
        self.path = os.path.abspath(path)
        self.name = re.sub(r"\.ya?ml$", "", os.path.basename(path))
        self.description = ""
        self.parameters = []  # [(config key, [values])], file order
        self.fixed = []       # [(config key, value)]
        self.forests = list(FORESTS)
        self.pilots = list(range(1, MAX_PILOT + 1))
        self.seeds = 1
        self.pilot_styles = ["gap"]
        self.pilot_trust_couplings = [1.0]
        self.methods = list(METHODS)
        self.goal_x_m = None  # None: the binary's default (the forest's far end)

    @property
    def keys(self):
        return [key for key, _ in self.parameters]

    def combinations(self):
        """Every combination of the parameter values (tuples in key order), file order."""
        return list(itertools.product(*[values for _, values in self.parameters]))


def value_text(value):
    """A value as given to --set and written to results.csv: YAML scalars as YAML spells them,
    lists and maps as YAML flow (JSON)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)  # the shortest text that reads back as the same double
    if isinstance(value, str):
        return value
    return json.dumps(value, separators=(",", ":"))


def _load_yaml(path):
    """The sweep file as Python data; a key given twice in one map is an error (PyYAML would
    keep the last one silently)."""
    try:
        import yaml
    except ImportError:
        raise SweepError("reading a sweep file needs python3-yaml (`orchestration/trustfly "
                         "setup` installs it)") from None

    class StrictLoader(yaml.SafeLoader):
        pass

    def construct_mapping(loader, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = loader.construct_object(key_node, deep=deep)
            if key in seen:
                raise SweepError(f"'{key}' is given twice (line {key_node.start_mark.line + 1})")
            seen.add(key)
        return yaml.SafeLoader.construct_mapping(loader, node, deep)

    StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
                                 construct_mapping)
    try:
        with open(path, encoding="utf-8") as f:
            return yaml.load(f, Loader=StrictLoader)
    except OSError as e:
        raise SweepError(f"cannot read it: {e.strerror}") from None
    except yaml.YAMLError as e:
        raise SweepError(f"not valid YAML: {e}") from None


def _is_int(v):
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _choices(doc, field, allowed):
    value = doc[field]
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not value:
        raise SweepError(f"{field}: expected a non-empty list of {', '.join(allowed)}")
    out = []
    for v in value:
        if v not in allowed:
            raise SweepError(f"{field}: '{v}' is not one of {', '.join(allowed)}")
        if v in out:
            raise SweepError(f"{field}: '{v}' is given twice")
        out.append(v)
    return out


def _config_key(section, key):
    if not isinstance(key, str) or not key.strip():
        raise SweepError(f"{section}: config key {key!r} is not a dotted name "
                         "(e.g. planner.selection.trust_weight)")
    if "=" in key or any(c.isspace() for c in key):
        raise SweepError(f"{section}: config key '{key}' may not contain '=' or spaces")
    return key


def load_sweep(path):
    """The Sweep of a file. Raises SweepError naming the field (or config key) that is wrong;
    the config values themselves are checked by check_configs."""
    doc = _load_yaml(path)
    sweep = Sweep(path)
    if not isinstance(doc, dict):
        raise SweepError("expected a map of fields (" + ", ".join(FIELDS) + ")")
    for field in doc:
        if field not in FIELDS:
            raise SweepError(f"unknown field '{field}' (fields: {', '.join(FIELDS)})")
    if "name" in doc:
        if not isinstance(doc["name"], str) or not re.fullmatch(r"[A-Za-z0-9._-]+", doc["name"]):
            raise SweepError("name: expected letters, digits, '.', '_' or '-'")
        sweep.name = doc["name"]
    if "description" in doc:
        if not isinstance(doc["description"], str):
            raise SweepError("description: expected text")
        sweep.description = doc["description"].strip()
    params = doc.get("parameters")
    if not isinstance(params, dict) or not params:
        raise SweepError("parameters: expected a map of config keys to lists of values, e.g. "
                         "{planner.selection.trust_weight: [0, 1, 2]}")
    for key, values in params.items():
        key = _config_key("parameters", key)
        if not isinstance(values, list):
            raise SweepError(f"parameters: {key}: expected a list of values, not "
                             f"{value_text(values)!r}")
        if not values:
            raise SweepError(f"parameters: {key}: the list of values is empty")
        texts = []
        for v in values:
            if v is None:
                raise SweepError(f"parameters: {key}: a value is empty (null)")
            if value_text(v) in texts:
                raise SweepError(f"parameters: {key}: value {value_text(v)} is given twice")
            texts.append(value_text(v))
        sweep.parameters.append((key, list(values)))
    fixed = doc.get("set", {})
    if not isinstance(fixed, dict):
        raise SweepError("set: expected a map of config keys to values")
    for key, value in fixed.items():
        key = _config_key("set", key)
        if key in sweep.keys:
            raise SweepError(f"set: {key} is also a parameter")
        if value is None:
            raise SweepError(f"set: {key}: the value is empty (null)")
        sweep.fixed.append((key, value))
    if "forests" in doc:
        sweep.forests = _choices(doc, "forests", FORESTS)
    if "pilot_styles" in doc:
        sweep.pilot_styles = _choices(doc, "pilot_styles", PILOT_STYLES)
    if "methods" in doc:
        sweep.methods = _choices(doc, "methods", METHODS)
    if "pilots" in doc:
        pilots = doc["pilots"]
        if _is_int(pilots):
            if not 1 <= pilots <= MAX_PILOT:
                raise SweepError(f"pilots: {pilots} is not in 1..{MAX_PILOT}")
            sweep.pilots = list(range(1, pilots + 1))
        elif isinstance(pilots, list) and pilots:
            sweep.pilots = []
            for p in pilots:
                if not _is_int(p) or not 1 <= p <= MAX_PILOT:
                    raise SweepError(f"pilots: {p!r} is not a pilot number in 1..{MAX_PILOT}")
                if p in sweep.pilots:
                    raise SweepError(f"pilots: {p} is given twice")
                sweep.pilots.append(p)
        else:
            raise SweepError(f"pilots: expected N (pilots 1..N) or a non-empty list of pilot "
                             f"numbers in 1..{MAX_PILOT}")
    if "seeds" in doc:
        if not _is_int(doc["seeds"]) or doc["seeds"] < 1:
            raise SweepError(f"seeds: expected a positive integer (forests per pilot and "
                             f"density), not {doc['seeds']!r}")
        sweep.seeds = doc["seeds"]
    if "pilot_trust_couplings" in doc:
        couplings = doc["pilot_trust_couplings"]
        couplings = couplings if isinstance(couplings, list) else [couplings]
        if not couplings:
            raise SweepError("pilot_trust_couplings: the list is empty")
        sweep.pilot_trust_couplings = []
        for c in couplings:
            if not _is_number(c) or not (c >= 0.0 and math.isfinite(c)):
                raise SweepError(f"pilot_trust_couplings: {c!r} is not a finite number >= 0")
            if float(c) in sweep.pilot_trust_couplings:
                raise SweepError(f"pilot_trust_couplings: {c} is given twice")
            sweep.pilot_trust_couplings.append(float(c))
    if "goal_x_m" in doc:
        g = doc["goal_x_m"]
        if not _is_number(g) or not (g >= 0.0 and math.isfinite(g)):
            raise SweepError(f"goal_x_m: {g!r} is not a distance >= 0 m")
        sweep.goal_x_m = float(g) if g > 0 else None
    return sweep


def coupling_text(c):  # as report_data.formatCoupling
    return format(c, "g")


def flight_dir_name(forest, method, pilot, seed, style, coupling):  # report_data.flightDirName
    name = f"{forest}_{method}_p{pilot}_s{seed}"
    if style != "gap":
        name += f"_{style}"
    if coupling != 1.0:
        name += f"_c{coupling_text(coupling)}"
    return name


def combination_tags(sweep):
    """{combination: folder name}: `key=value[,key=value]`, characters outside
    [A-Za-z0-9._=,+-] as '_'; a long or clashing one is named by a hash of its values."""
    import hashlib
    tags = {}
    for combo in sweep.combinations():
        text = ",".join(f"{k}={value_text(v)}" for k, v in zip(sweep.keys, combo))
        tag = re.sub(r"[^A-Za-z0-9._=,+-]", "_", text)
        if len(tag) > MAX_TAG_CHARS or tag in tags.values():
            tag = "combination-" + hashlib.sha256(text.encode("utf-8")).hexdigest()[:12]
        tags[combo] = tag
    return tags


def override_flags(pairs):
    flags = []
    for key, value in pairs:
        flags += ["--set", f"{key}={value_text(value)}"]
    return flags


def _check(binary, root, flags):
    """(exit code, stdout lines, the binary's last stderr line) of one --check-config call."""
    cmd = [binary, "--root", root, "--check-config"] + flags
    try:
        res = subprocess.run(cmd, capture_output=True, text=True, timeout=CHECK_TIMEOUT_S,
                             stdin=subprocess.DEVNULL)
    except (OSError, subprocess.TimeoutExpired) as e:
        return 1, [], f"{os.path.basename(binary)} --check-config: {e}"
    lines = [l.strip() for l in res.stderr.splitlines() if l.strip()]
    return res.returncode, [l.strip() for l in res.stdout.splitlines() if l.strip()], (
        lines[-1] if lines else f"exit code {res.returncode}, no message")


def check_configs(binary, root, sweep, staging, log):
    """Validate the sweep's values with the binary before any flight: the flight flags (the
    largest pilot and coupling, the goal) and `set` once, then every combination of the
    parameters. Each combination's effective
    configuration is written to staging/<tag>/. Returns ({combination: tag}, {tag: [config
    files]}); raises SweepError with every bad combination's message."""
    flags = ["--pilot", str(max(sweep.pilots)), "--pilot-trust-coupling",
             coupling_text(max(sweep.pilot_trust_couplings))]
    if sweep.goal_x_m is not None:
        flags += ["--goal-x", format(sweep.goal_x_m, "g")]
    rc, _, message = _check(binary, root, flags + override_flags(sweep.fixed))
    if rc != 0:
        field = next((f for flag, f in FLAG_FIELDS.items()
                      if re.search(re.escape(flag) + r"\b(?!-)", message)),
                     "set" if sweep.fixed else "")
        raise SweepError(f"{field}: {message}" if field else message)
    tags = combination_tags(sweep)
    files, problems = {}, []
    t0 = time.monotonic()
    for combo, tag in tags.items():
        pairs = list(zip(sweep.keys, combo)) + sweep.fixed
        rc, listed, message = _check(binary, root, override_flags(pairs) + [
            "--write-config", os.path.join(staging, tag)])
        if rc != 0:
            values = ", ".join(f"{k} = {value_text(v)}" for k, v in zip(sweep.keys, combo))
            if message not in (m for _, m in problems):
                problems.append((values, message))
            continue
        if not listed:
            raise SweepError(f"{os.path.basename(binary)} --check-config listed no config files")
        files[tag] = listed
    if problems:
        shown = "; ".join(f"parameters: {values}: {message}" for values, message in problems[:5])
        more = f" (and {len(problems) - 5} more)" if len(problems) > 5 else ""
        raise SweepError(shown + more)
    log(f"configuration checked: {len(tags)} combination(s) of "
        f"{', '.join(sweep.keys)} ({time.monotonic() - t0:.1f} s)")
    return tags, files


def build_flights(sweep, tags, roots, flights_dir):
    """The flights of the grid in order: combinations x forests x pilots x seeds x styles x
    couplings x methods. Each item is (flight, name, identity, flags, dest, ConfigRoot) for
    runner.BatchRun.fly; flight = (combination, forest, method, pilot, seed, style, coupling).
    The k-th forest (k = 1..seeds) of pilot p has seed p + 100 (k - 1), as in experiment."""
    flights = []
    for combo, tag in tags.items():
        overrides = ";".join(sorted(f"{k}={value_text(v)}"
                                    for k, v in list(zip(sweep.keys, combo)) + sweep.fixed))
        for forest in sweep.forests:
            for pilot in sweep.pilots:
                for k in range(1, sweep.seeds + 1):
                    seed = pilot + 100 * (k - 1)
                    for style in sweep.pilot_styles:
                        for coupling in sweep.pilot_trust_couplings:
                            for method in sweep.methods:
                                identity = {"forest": forest, "method": method,
                                            "pilot": str(pilot), "seed": str(seed),
                                            "pilot_style": style,
                                            "pilot_trust_coupling": coupling_text(coupling),
                                            "config_overrides": overrides}
                                flags = ["--forest", forest, "--method", method, "--pilot",
                                         str(pilot), "--seed", str(seed), "--pilot-style",
                                         style, "--pilot-trust-coupling",
                                         coupling_text(coupling)]
                                if sweep.goal_x_m is not None:
                                    identity["goal_x_m"] = format(sweep.goal_x_m, "g")
                                    flags += ["--goal-x", format(sweep.goal_x_m, "g")]
                                name = os.path.join(tag, flight_dir_name(
                                    forest, method, pilot, seed, style, coupling))
                                flight = (combo, forest, method, pilot, seed, style, coupling)
                                flights.append((flight, name, identity, flags,
                                                os.path.join(flights_dir, name), roots[tag]))
    return flights


def _flights_per_combination(sweep):
    return (len(sweep.forests) * len(sweep.pilots) * sweep.seeds * len(sweep.pilot_styles) *
            len(sweep.pilot_trust_couplings) * len(sweep.methods))


def _cell(metrics, key, flight):
    """A results.csv cell: the flight's identity when metrics.json lacks it, booleans as 0/1,
    absent or null values empty (the report reads them as NaN)."""
    identity = dict(zip(IDENTITY_KEYS, flight[1:]))
    v = metrics.get(key)
    if v is None and key in identity:
        v = identity[key]
    return "" if v is None else (int(v) if isinstance(v, bool) else v)


def write_results(path, sweep, flights, outcome, metric_keys):
    """results.csv: one row per flight: the swept keys, the flights.csv columns (metric_keys),
    error (empty for a flight that flew) and flight (its folder under OUT/flights)."""
    import csv
    tmp = path + f".tmp{os.getpid()}"
    with open(tmp, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(sweep.keys + list(metric_keys) + ["error", "flight"])
        for flight, name, *_ in flights:
            swept = [value_text(v) for v in flight[0]]
            if flight in outcome.results:
                m = outcome.results[flight]
                w.writerow(swept + [_cell(m, k, flight) for k in metric_keys] + ["", name])
            else:
                error = outcome.errors.get(flight, "not flown")
                w.writerow(swept + [_cell({}, k, flight) for k in metric_keys] + [error, name])
    os.replace(tmp, path)


class Context:
    """What `trustfly sweep` hands over: binary, root, metric_keys (the flights.csv columns),
    report (the report script), python (its interpreter), log(msg), progress(total, t0, done,
    failed, cached, flown), ensure_distributed() -> exit code, build() (install and build)."""

    def __init__(self, **kw):
        self.__dict__.update(kw)


class _Terminated(KeyboardInterrupt):
    """SIGTERM, handled as Ctrl-C: stop the flights, keep the cache."""


def main(args, ctx):
    """`trustfly sweep`. Exit codes: 0; 1 some flight failed; 2 a bad sweep file, value or
    option, no build or no cluster (before any flight); 130 interrupted (the finished flights
    are in the cache); else the report's."""
    log = ctx.log
    try:
        sweep = load_sweep(args.sweep)
    except SweepError as e:
        log(f"error: {args.sweep}: {e}")
        return 2
    if args.retries < 0:
        log("error: --retries must be at least 0")
        return 2
    if args.jobs < 0:
        log("error: --jobs must be at least 1")
        return 2
    if args.cluster:
        if args.jobs:
            log("error: --jobs sizes the local pool; with --cluster the workers' threads decide "
                "how many flights run at once")
            return 2
        try:
            runner.parse_cluster(args.cluster)
        except ValueError as e:
            log(f"error: {e}")
            return 2
        rc = ctx.ensure_distributed()
        if rc:
            return rc
    if not args.no_build:
        ctx.build()
    if not os.access(ctx.binary, os.X_OK):
        log(f"error: {ctx.binary} is not built (run `orchestration/trustfly build`, or leave "
            "out --no-build)")
        return 2
    out_dir = os.path.abspath(args.out or os.path.join(ctx.root, "out", f"sweep-{sweep.name}"))
    staging = tempfile.mkdtemp(prefix="trustfly-sweep-configs-")
    try:
        try:
            tags, files = check_configs(ctx.binary, ctx.root, sweep, staging, log)
        except SweepError as e:
            log(f"error: {args.sweep}: {e}")
            return 2
        if args.check:
            log(f"{args.sweep}: valid; {len(tags) * _flights_per_combination(sweep)} flights "
                "(--check: none flown)")
            return 0
        # Every value is valid: the effective configurations go to OUT/configs/.
        configs_dir = os.path.join(out_dir, "configs")
        os.makedirs(configs_dir, exist_ok=True)
        roots = {}
        for tag in tags.values():
            dest = os.path.join(configs_dir, tag)
            shutil.rmtree(dest, ignore_errors=True)
            shutil.copytree(os.path.join(staging, tag), dest)
            try:
                roots[tag] = runner.ConfigRoot(dest, files[tag])
            except runner.SetupError as e:
                log(f"error: {e}")
                return 2
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    shutil.copyfile(sweep.path, os.path.join(out_dir, "sweep.yaml"))
    flights_dir = os.path.join(out_dir, "flights")
    os.makedirs(flights_dir, exist_ok=True)
    flights = build_flights(sweep, tags, roots, flights_dir)
    cache_dir = os.path.abspath(args.cache or os.path.join(out_dir, "cache"))
    jobs = args.jobs or (os.cpu_count() or 2)
    log(f"sweep {sweep.name}: {len(flights)} flights ({len(tags)} combination(s) x "
        f"{len(sweep.forests)} forest(s) x {len(sweep.pilots)} pilot(s) x {sweep.seeds} "
        f"seed(s) x {len(sweep.pilot_styles)} style(s) x {len(sweep.pilot_trust_couplings)} "
        f"coupling(s) x {len(sweep.methods)} method(s))")
    t0 = time.monotonic()
    outcome = _fly(args, ctx, flights, cache_dir, jobs, t0)
    if isinstance(outcome, int):
        return outcome
    wall = time.monotonic() - t0
    failed = len(outcome.errors)
    write_results(os.path.join(out_dir, "results.csv"), sweep, flights, outcome, ctx.metric_keys)
    log(f"{len(flights)} flights in {wall:.0f} s: {outcome.flown} flown, {outcome.cached} from "
        f"the cache, {failed} failed")
    failed_flights = [(name, outcome.errors[fl]) for fl, name, *_ in flights
                      if fl in outcome.errors]
    for name, error in failed_flights[:10]:
        log(f"  failed: {name}: {error}")
    if failed > 10:
        log(f"  ... {failed - 10} more failed flights (the error column of results.csv)")
    with open(os.path.join(out_dir, "sweep.json"), "w", encoding="utf-8") as f:
        json.dump({"name": sweep.name, "description": sweep.description, "file": sweep.path,
                   "parameters": [{"key": k, "values": [value_text(v) for v in values]}
                                  for k, values in sweep.parameters],
                   "set": {k: value_text(v) for k, v in sweep.fixed},
                   "factors": {"forests": sweep.forests, "pilots": sweep.pilots,
                               "seeds_per_pilot": sweep.seeds,
                               "pilot_styles": sweep.pilot_styles,
                               "pilot_trust_couplings": sweep.pilot_trust_couplings,
                               "methods": sweep.methods, "goal_x_m": sweep.goal_x_m},
                   "combinations": [{"folder": tag, "values": [value_text(v) for v in combo],
                                     "config_root": roots[tag].path}
                                    for combo, tag in tags.items()],
                   "flights": len(flights), "completed": len(outcome.results),
                   "flown": outcome.flown, "cached": outcome.cached, "failed": failed,
                   "failed_flights": [{"flight": n, "error": e} for n, e in failed_flights],
                   "wall_time_s": wall, "jobs": None if args.cluster else jobs,
                   "cluster": args.cluster, "cache": cache_dir}, f, indent=2)
        f.write("\n")
    rc = 0
    if not args.no_report:
        log("writing the report")
        rc = subprocess.run([ctx.python, ctx.report, out_dir]).returncode
        if rc == 0:
            log(f"report: {os.path.join(out_dir, 'sweep.md')}, figures in "
                f"{os.path.join(out_dir, 'figures')}")
    return 1 if failed else rc


def _fly(args, ctx, flights, cache_dir, jobs, t0):
    """The flights through the cache on the local pool or --cluster: the runner's Outcome, or
    an exit code (2 the flights cannot start, 130 interrupted)."""
    run = runner.BatchRun(ctx.binary, ctx.root, cache_dir, args.retries, ctx.log)

    def show(outcome, total):
        done = len(outcome.results) + len(outcome.errors)
        ctx.progress(total, t0, done, len(outcome.errors), outcome.cached,
                     outcome.flown + len(outcome.errors))

    def on_term(signum, frame):
        raise _Terminated()

    previous = signal.signal(signal.SIGTERM, on_term)
    try:
        run.prepare()
        ctx.log(f"cache {cache_dir}")
        if args.cluster:
            pool_cm = runner.dask_cluster(runner.parse_cluster(args.cluster), run, args.retries,
                                          ctx.log)
        else:
            pool_cm = runner.local_pool(jobs, args.retries)
        with pool_cm as pool:
            outcome = run.fly(flights, pool, show)
        print()
        return outcome
    except runner.SetupError as e:
        ctx.log(f"error: {e}")
        return 2
    except KeyboardInterrupt:
        print()
        ctx.log(f"interrupted: every flight that had finished is in the cache ({cache_dir}); "
                "the same command flies only the rest")
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)
