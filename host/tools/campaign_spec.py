"""The campaign spec of rcs-campaign: reading a TOML spec (host/scenarios/
campaigns/NAME.toml), checking it, and expanding its grid and random draws
into cases with stable ids and seeds. Errors are BadSpec, one line naming the
file and the key."""
import hashlib
import itertools
import json
import math
import sys
import tomllib
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import scenarios  # noqa: E402

ROOT = scenarios.ROOT
CAMPAIGN_DIR = ROOT / "host" / "scenarios" / "campaigns"

SPEC_KEYS = {
    "scenario": (lambda v: isinstance(v, str), "a scenario name or .toml path"),
    "set": (lambda v: isinstance(v, dict), "a table of fixed overrides {\"section.key\" = value}"),
    "grid": (lambda v: isinstance(v, dict),
             "a table {\"section.key\" = [values] or {linspace|logspace = [lo, hi, n]}}"),
    "random": (lambda v: isinstance(v, dict),
               "a table with n, seed and {\"section.key\" = {uniform|loguniform|normal = [a, b]}}"),
    "metrics": (lambda v: isinstance(v, list) and v and all(isinstance(m, str) for m in v),
                "a list of analysis keys (rcs-run's summary.json)"),
    "timeout_s": (lambda v: _number(v) and v > 0, "a number > 0"),
    "transport": (lambda v: v in ("lcm", "can", "batch"), "lcm, can or batch"),
    "seed_key": (lambda v: isinstance(v, str), "the scenario key that gets each case's seed (plant.seed)"),
    "plot": (lambda v: isinstance(v, dict), "a table {x = \"section.key\", y = \"metric\"}"),
}
GRID_FORMS = ("linspace", "logspace")
DRAWS = ("uniform", "loguniform", "normal")
DEFAULT_TIMEOUT_S = 120.0


class BadSpec(Exception):
    """A one-line error naming the spec file and the key."""


def _number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)




# ---------------------------------------------------------------- the spec

def spec_path(name):
    p = Path(name)
    if p.suffix == ".toml" or "/" in str(name) or p.exists():
        return p if p.is_absolute() else Path.cwd() / p
    return CAMPAIGN_DIR / f"{name}.toml"


def read_spec(path):
    """The spec's table, its keys and shapes checked (BadSpec names the key)."""
    try:
        spec = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise BadSpec(f"{path}: no such campaign spec") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
        raise BadSpec(f"{path}: {e}") from None
    for key, val in spec.items():
        if key not in SPEC_KEYS:
            raise BadSpec(f"{path}: {key}: unknown key (known: {', '.join(SPEC_KEYS)})")
        ok, expected = SPEC_KEYS[key]
        if not ok(val):
            raise BadSpec(f"{path}: {key}: expected {expected}")
    for key in ("scenario", "metrics"):
        if key not in spec:
            raise BadSpec(f"{path}: {key}: missing ({SPEC_KEYS[key][1]})")
    for key, val in spec.get("plot", {}).items():
        if key not in ("x", "y") or not isinstance(val, str):
            raise BadSpec(f"{path}: plot.{key}: expected x = \"section.key\" and/or y = \"metric\"")
    if "grid" not in spec and "random" not in spec:
        raise BadSpec(f"{path}: give a [grid] or a [random] table (or both)")
    return spec


def grid_values(path, key, val):
    """The values of one grid axis: a list, or {linspace|logspace = [lo, hi, n], size = k}
    (logspace: n values from lo to hi, evenly spaced in log; size k: each value repeated k times,
    a value per joint)."""
    where = f"{path}: grid.{key}"
    if isinstance(val, list):
        if not val:
            raise BadSpec(f"{where}: an empty list")
        return val
    if not isinstance(val, dict):
        raise BadSpec(f"{where}: expected a list of values or {{linspace|logspace = [lo, hi, n]}}")
    forms = [f for f in val if f in GRID_FORMS]
    extra = set(val) - set(GRID_FORMS) - {"size"}
    if len(forms) != 1 or extra:
        raise BadSpec(f"{where}: expected one of {', '.join(GRID_FORMS)} (and size), got {', '.join(val)}")
    form = forms[0]
    arg = val[form]
    if not (isinstance(arg, list) and len(arg) == 3 and all(_number(x) for x in arg)) or \
            not (isinstance(arg[2], int) and arg[2] >= 1):
        raise BadSpec(f"{where}: {form}: expected [lo, hi, n] with n an integer >= 1")
    lo, hi, n = arg
    if form == "logspace" and not (lo > 0 and hi > 0):
        raise BadSpec(f"{where}: logspace: lo and hi must be > 0, got {lo}, {hi}")
    if n == 1:
        vals = [float(lo)]
    elif form == "linspace":
        vals = [lo + (hi - lo) * i / (n - 1) for i in range(n)]
    else:
        vals = [math.exp(math.log(lo) + (math.log(hi) - math.log(lo)) * i / (n - 1)) for i in range(n)]
    return _sized(where, vals, val.get("size"), lambda v, k: [v] * k)


def _sized(where, vals, size, expand):
    if size is None:
        return vals
    if not (isinstance(size, int) and not isinstance(size, bool) and size >= 1):
        raise BadSpec(f"{where}: size: expected an integer >= 1")
    return [expand(v, size) for v in vals]


def random_table(path, table):
    """(n, seed, {key: (draw, a, b, size)}) of the [random] table."""
    n, seed = table.get("n"), table.get("seed")
    if not (isinstance(n, int) and not isinstance(n, bool) and n >= 1):
        raise BadSpec(f"{path}: random.n: expected an integer >= 1 (the number of draws)")
    if not (isinstance(seed, int) and not isinstance(seed, bool) and seed >= 0):
        raise BadSpec(f"{path}: random.seed: expected an integer >= 0")
    draws = {}
    for key, val in table.items():
        if key in ("n", "seed"):
            continue
        where = f"{path}: random.{key}"
        forms = [f for f in val if f in DRAWS] if isinstance(val, dict) else []
        if len(forms) != 1 or set(val) - set(DRAWS) - {"size"}:
            raise BadSpec(f"{where}: expected {{uniform|loguniform|normal = [a, b]}} (and size)")
        form = forms[0]
        arg = val[form]
        if not (isinstance(arg, list) and len(arg) == 2 and all(_number(x) for x in arg)):
            raise BadSpec(f"{where}: {form}: expected [a, b] (normal: [mean, std])")
        a, b = arg
        if form == "normal" and not b >= 0:
            raise BadSpec(f"{where}: normal: std must be >= 0, got {b}")
        if form != "normal" and not a <= b:
            raise BadSpec(f"{where}: {form}: expected a <= b, got [{a}, {b}]")
        if form == "loguniform" and not a > 0:
            raise BadSpec(f"{where}: loguniform: a must be > 0, got {a}")
        size = val.get("size")
        if size is not None and not (isinstance(size, int) and not isinstance(size, bool) and size >= 1):
            raise BadSpec(f"{where}: size: expected an integer >= 1")
        draws[key] = (form, float(a), float(b), size)
    return n, seed, draws


def case_seed(spec_seed, index):
    """A case's seed: a 31-bit hash of the spec's seed and the case's index (a
    valid seed for the programs' --seed as well)."""
    h = hashlib.sha256(f"{spec_seed}:{index}".encode()).digest()
    return int.from_bytes(h[:4], "little") & 0x7FFFFFFF


def draw(draws, seed):
    """{key: value} of one case's random draws: numpy's PCG64 of the case's seed."""
    import numpy as np
    rng = np.random.default_rng(seed)
    out = {}
    for key, (form, a, b, size) in draws.items():
        k = size or 1
        if form == "uniform":
            x = rng.uniform(a, b, k)
        elif form == "loguniform":
            x = np.exp(rng.uniform(math.log(a), math.log(b), k))
        else:
            x = rng.normal(a, b, k)
        out[key] = [float(v) for v in x] if size else float(x[0])
    return out


def case_id(scenario, overrides, seed):
    text = json.dumps({"scenario": scenario, "overrides": overrides, "seed": seed}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def expand(path, spec):
    """The cases of a spec, in order: [{id, index, scenario, overrides, seed}].
    The grid's product (the first key varies slowest), each point with the
    random table's n draws; a case's seed seeds its draws and goes to seed_key."""
    fixed = dict(spec.get("set", {}))
    axes = [(k, grid_values(path, k, v)) for k, v in spec.get("grid", {}).items()]
    n, spec_seed, draws = random_table(path, spec["random"]) if "random" in spec else (1, 0, {})
    seed_key = spec.get("seed_key")
    cases = []
    for point in itertools.product(*[vals for _, vals in axes]):
        for _ in range(n):
            index = len(cases)
            seed = case_seed(spec_seed, index)
            overrides = {**fixed, **dict(zip([k for k, _ in axes], point)), **draw(draws, seed)}
            if seed_key:
                overrides[seed_key] = seed
            cases.append({"id": case_id(spec["scenario"], overrides, seed), "index": index,
                          "scenario": spec["scenario"], "overrides": overrides, "seed": seed})
    return cases


def toml_value(v):
    """A --set value in TOML (what scenarios.load reads back exactly)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, str):
        return json.dumps(v)
    return str(v)


def set_args(overrides):
    return [a for k, v in overrides.items() for a in ("--set", f"{k}={toml_value(v)}")]


def check_cases(path, spec, cases):
    """Every case's scenario and overrides as scenarios.load reads them (the
    scenario exists, the sections and top-level keys are known)."""
    scn = scenario_path(path, spec["scenario"])
    for case in cases:
        sets = [f"{k}={toml_value(v)}" for k, v in case["overrides"].items()]
        try:
            scenarios.load(str(scn), sets)
        except scenarios.ScenarioError as e:
            raise BadSpec(f"{path}: case {case['id']}: {e}") from None
    return scn


def scenario_path(path, name):
    """A scenario name of host/scenarios, or a path relative to the spec."""
    near = (path.parent / name) if name.endswith(".toml") else None
    if near is not None and near.exists():
        return near
    p = scenarios.path_of(name)
    if not p.exists():
        raise BadSpec(f"{path}: scenario: no scenario {name} ({p})")
    return p


# ---------------------------------------------------------------- transport
