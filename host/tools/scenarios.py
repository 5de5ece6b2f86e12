"""Scenario files: one run of the stack as data (host/scenarios/NAME.toml).

A file names the robot (host/robots/ROBOT.robot), the duration and the clock at
its top level, and the options of the programs in sections whose keys are the
programs' own long options with '-' written '_' (the convention of
`rcs-fw --config`):
  [firmware]  rcs-fw:  controller, gains, trajectory, limits;
  [plant]     rcs-sim: payload, disturbance, friction, sensors, start;
  [faults]    rcs-sim: the --inject-* faults;
  [analysis]  analyze_run: settle_s.
`extends = "OTHER"` starts from another scenario (its keys first, in order);
`drop = ["section.key", ..]` removes inherited keys. Values: a number, a
string, a list of numbers (joined with commas) or true (a flag).

What a key means and its range are the programs' business: check() runs
rcs-fw and rcs-sim with the scenario's options and an LCM URL no provider
knows, so they parse and validate every option and stop before they talk,
and their own error names the key. Stdlib only (tomllib: Python 3.11)."""
import math
import re
import shlex
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCENARIO_DIR = ROOT / "host" / "scenarios"
PROGRAM_SECTIONS = {"firmware": "rcs-fw", "plant": "rcs-sim", "faults": "rcs-sim"}
ANALYSIS_KEYS = ("settle_s",)
TOP_KEYS = ("robot", "duration_s", "clock", "extends", "drop")
CLOCKS = ("lockstep", "realtime")
# Options the runner owns (the top-level keys and the transport of rcs-run).
RUNNER_OPTIONS = {"robot", "clock", "duration", "lcm_url", "transport", "iface", "can", "dbc", "help"}
# Option values that are files of the repository, relative to its root.
PATH_KEYS = {"excitation", "config"}
# The URL of check(): parsed by the programs, refused by LCM.
CHECK_URL = "check-only://"


class ScenarioError(ValueError):
    """A one-line error naming the file and the key."""


def path_of(name):
    """The file of a scenario name (host/scenarios/NAME.toml) or path."""
    p = Path(name)
    if p.suffix == ".toml" or p.exists() or "/" in str(name):
        return p if p.is_absolute() else Path.cwd() / p
    return SCENARIO_DIR / f"{name}.toml"


def _read(path, seen=()):
    """The merged table of a file and what it extends: {top key: value, section: {key: value}}."""
    if path in seen:
        raise ScenarioError(f"{path}: extends itself")
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such scenario file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ScenarioError(f"{path}: {e}") from None
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError(f"{path}: {e}") from None
    base = {}
    if "extends" in data:
        if not isinstance(data["extends"], str):
            raise ScenarioError(f"{path}: extends: expected a scenario name")
        near = path.parent / f"{data['extends']}.toml"     # a sibling first, then host/scenarios
        base = _read(near if near.exists() else path_of(data["extends"]), (*seen, path))
    for item in data.get("drop", []):
        section, _, key = str(item).partition(".")
        if key not in base.get(section, {}):
            raise ScenarioError(f"{path}: drop: {item} is not inherited")
        del base[section][key]
    for k, v in data.items():
        if k in ("extends", "drop"):
            continue
        if isinstance(v, dict):
            base.setdefault(k, {}).update(v)
        else:
            base[k] = v
    return base


def _parse_value(text):
    """A --set value: TOML (0.2, [5, 5], "pos", true) or else the bare string (5,5; pos)."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def _validate_shape(path, data):
    for k, v in data.items():
        where = f"{path}: {k}"
        if isinstance(v, dict):
            if k not in PROGRAM_SECTIONS and k != "analysis":
                raise ScenarioError(f"{where}: unknown section (known: {', '.join([*PROGRAM_SECTIONS, 'analysis'])})")
            for key, val in v.items():
                kw = f"{path}: {k}.{key}"
                if k == "analysis":
                    if key not in ANALYSIS_KEYS:
                        raise ScenarioError(f"{kw}: unknown key (known: {', '.join(ANALYSIS_KEYS)})")
                    if isinstance(val, bool) or not isinstance(val, (int, float)) or val < 0:
                        raise ScenarioError(f"{kw}: expected a number >= 0")
                    continue
                if key.replace("-", "_") in RUNNER_OPTIONS:
                    raise ScenarioError(f"{kw}: set by the runner (top-level robot/duration_s/clock, "
                                        "or rcs-run --transport/--iface/--can)")
                ok = (isinstance(val, (str, int, float)) or
                      (isinstance(val, list) and val and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                                             for x in val)))
                if not ok or val is False:
                    raise ScenarioError(f"{kw}: expected a number, a string, a list of numbers or true")
        elif k not in TOP_KEYS:
            raise ScenarioError(f"{where}: unknown key (known: {', '.join(TOP_KEYS)}, and the sections "
                                f"{', '.join([*PROGRAM_SECTIONS, 'analysis'])})")
    if not isinstance(data.get("robot"), str):
        raise ScenarioError(f"{path}: robot: expected the name of a host/robots/*.robot file")
    if not (ROOT / "host/robots" / f"{data['robot']}.robot").exists():
        raise ScenarioError(f"{path}: robot: no host/robots/{data['robot']}.robot")
    if data.get("clock", "lockstep") not in CLOCKS:
        raise ScenarioError(f"{path}: clock: expected {' or '.join(CLOCKS)}")
    d = data.get("duration_s")
    if d is not None and (isinstance(d, bool) or not isinstance(d, (int, float)) or not d > 0):
        raise ScenarioError(f"{path}: duration_s: expected a number > 0")


def _arg_value(key, val, root):
    if isinstance(val, list):
        return ",".join(repr(x) if isinstance(x, float) else str(x) for x in val)
    if isinstance(val, float):
        return repr(val)
    if key in PATH_KEYS and not Path(val).is_absolute():
        return f"{root}/{val}" if root else val
    return str(val)


def options(table, root=None):
    """The command-line options of one section: {"elbow": "pos", "rt": true} -> ["--elbow", "pos", "--rt"]."""
    args = []
    for key, val in table.items():
        args.append("--" + key.replace("_", "-"))
        if val is not True:
            args.append(_arg_value(key, val, root))
    return args


class Scenario:
    """A loaded scenario: the merged table, its name and file."""

    def __init__(self, path, data):
        self.path, self.data = path, data
        self.name = path.stem

    robot = property(lambda self: self.data["robot"])
    clock = property(lambda self: self.data.get("clock", "lockstep"))
    duration_s = property(lambda self: self.data.get("duration_s"))
    settle_s = property(lambda self: self.data.get("analysis", {}).get("settle_s"))

    def robot_file(self, root=ROOT):
        return f"{root}/host/robots/{self.robot}.robot"

    def section(self, name):
        return dict(self.data.get(name, {}))

    def fw_args(self, root=ROOT):
        """rcs-fw's options of the scenario (the runner adds --robot, --clock, --duration, the transport)."""
        return options(self.section("firmware"), root)

    def excitation_start(self):
        """q(0) of the firmware's joint excitation when the plant names no start
        of its own (an arm tracking an excitation starts on it, at rest), else None."""
        fw, plant = self.section("firmware"), self.section("plant")
        if fw.get("trajectory", fw.get("traj")) != "fourier" or "excitation" not in fw or \
                {"q0", "start_pose", "start_xy"} & set(plant):
            return None
        exc_path = Path(fw["excitation"]) if Path(fw["excitation"]).is_absolute() else ROOT / fw["excitation"]
        try:
            exc = read_excitation(exc_path)
        except (OSError, ValueError, KeyError) as e:
            raise ScenarioError(f"{self.path}: firmware.excitation: {e}") from None
        return excitation_eval(exc, 0.0)[0] if exc.get("kind", "joint") == "joint" else None

    def sim_args(self, root=ROOT):
        """rcs-sim's options: the start of an excitation, the plant, then the faults."""
        q0 = self.excitation_start()
        start = ["--q0", ",".join(repr(x) for x in q0)] if q0 is not None else []
        return start + options(self.section("plant"), root) + options(self.section("faults"), root)

    def run_kwargs(self):
        """scenario.run()'s keyword arguments of the file's top level."""
        kw = {"robot": f"host/robots/{self.robot}.robot", "clock": self.clock}
        if self.duration_s is not None:
            kw["duration_s"] = self.duration_s
        return kw

    def shell_lines(self, root="/hil", bindir="bin", fw_extra=(), sim_extra=(), duration_s=None):
        """Shell functions `fw` and `sim` that start rcs-fw and rcs-sim with the
        scenario (paths under root; further arguments are appended): what a
        payload in the HIL VM sources instead of spelling options itself."""
        dur = self.duration_s if duration_s is None else duration_s
        common = ["--robot", self.robot_file(root), "--clock", self.clock] + \
                 (["--duration", str(dur)] if dur is not None else [])
        fw = [f"{bindir}/rcs-fw"] + common + self.fw_args(root) + list(fw_extra)
        sim = [f"{bindir}/rcs-sim"] + common + self.sim_args(root) + list(sim_extra)
        q = lambda c: " ".join(shlex.quote(a) for a in c)  # noqa: E731
        return [f"# scenario {self.name} ({self.path.name})", f'fw() {{ {q(fw)} "$@"; }}', f'sim() {{ {q(sim)} "$@"; }}']


def load(name, overrides=()):
    """The scenario of a name or path, with `section.key=value` overrides applied."""
    path = path_of(name)
    data = _read(path)
    for item in overrides:
        key, eq, text = item.partition("=")
        if not eq or not key:
            raise ScenarioError(f"{path}: --set {item}: expected section.key=value or key=value")
        section, dot, sub = key.partition(".")
        if dot:
            if section not in PROGRAM_SECTIONS and section != "analysis":
                raise ScenarioError(f"{path}: --set {key}: unknown section {section}")
            data.setdefault(section, {})[sub] = _parse_value(text)
        else:
            if key not in ("robot", "duration_s", "clock"):
                raise ScenarioError(f"{path}: --set {key}: unknown key (top-level: robot, duration_s, clock)")
            data[key] = _parse_value(text)
    _validate_shape(path, data)
    return Scenario(path, data)


# Fourier excitations (host/robots/*.exc, rcs-fw --trajectory fourier).
def read_excitation(path):
    """The .exc file as a dict (the robot-file syntax: `key = number`,
    `key = [..]`, `key = word`, `#` comments); a/b as per-series lists."""
    d = {}
    for line_no, line in enumerate(Path(path).read_text().splitlines(), 1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        key, sep, val = (s.strip() for s in line.partition("="))
        if not sep or not key:
            raise ValueError(f"{path}:{line_no}: expected key = value")
        if val.startswith("["):
            d[key] = [float(x) for x in val.strip("[]").split(",") if x.strip()]
        else:
            try:
                d[key] = float(val)
            except ValueError:
                d[key] = val
    n, h = int(d["num_joints"]), int(d["harmonics"])
    for k in ("fourier_a", "fourier_b"):
        if len(d[k]) != n * h:
            raise ValueError(f"{path}: {k} has {len(d[k])} values, expected {n * h}")
    d["a"] = [d["fourier_a"][j * h:(j + 1) * h] for j in range(n)]
    d["b"] = [d["fourier_b"][j * h:(j + 1) * h] for j in range(n)]
    return d


def excitation_eval(exc, t_s):
    """(q, qd, qdd) of the series at time t_s (lists, one entry per series)."""
    wf = 2 * math.pi * exc["base_frequency_hz"]
    q, qd, qdd = [], [], []
    for j, (a, b) in enumerate(zip(exc["a"], exc["b"])):
        x, v, acc = exc["q0"][j], 0.0, 0.0
        for l, (al, bl) in enumerate(zip(a, b), 1):
            s, c = math.sin(l * wf * t_s), math.cos(l * wf * t_s)
            x += (al * s - bl * c) / (l * wf)
            v += al * c + bl * s
            acc += l * wf * (bl * c - al * s)
        q.append(x)
        qd.append(v)
        qdd.append(acc)
    return q, qd, qdd


def _option_key(msg, sections, scn):
    """The scenario key a program's error line is about (its first --option)."""
    for opt in re.findall(r"--([A-Za-z][A-Za-z0-9-]*)", msg):
        key = opt.replace("-", "_")
        for s in sections:
            if key in scn.data.get(s, {}):
                return f"{s}.{key}"
    return None


def check(scn, build):
    """Raises ScenarioError if rcs-fw or rcs-sim refuses the scenario's options
    (unknown option, bad value, out of range), naming the file and key. The
    programs run with an LCM URL no provider knows: they parse and check all
    options, then fail to open LCM, which here means the options are good."""
    build = Path(build)
    common = ["--robot", scn.robot_file(), "--clock", scn.clock, "--lcm-url", CHECK_URL] + \
             (["--duration", str(scn.duration_s)] if scn.duration_s is not None else [])
    for prog, sections, args, timeout in (("rcs-fw", ["firmware"], scn.fw_args(), 60),
                                          ("rcs-sim", ["plant", "faults"], scn.sim_args(), 20)):
        exe = build / "bin" / prog
        if not exe.exists():
            raise ScenarioError(f"{exe}: not built (make all)")
        extra = ["--wait-state", "0.01"] if prog == "rcs-fw" else ["--wait-ready", "0.01"]
        p = subprocess.run([str(exe)] + common + extra + args, capture_output=True, text=True, timeout=timeout)
        if "cannot open LCM" in p.stderr:
            continue
        lines = [ln for ln in p.stderr.splitlines() if ln.startswith(prog + ":")] or p.stderr.splitlines() or [
            f"exit {p.returncode}"]
        msg = lines[0]
        key = _option_key(msg, sections, scn)
        raise ScenarioError(f"{scn.path}: {key + ': ' if key else ''}{msg}")


def main(argv=None):
    """`scenarios.py NAME [--set k=v ..] [--build DIR]`: checks a scenario and prints its commands."""
    import argparse
    ap = argparse.ArgumentParser(description=main.__doc__.split(":", 1)[1].strip())
    ap.add_argument("scenario")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--build", default=str(ROOT / "build"))
    a = ap.parse_args(argv)
    try:
        scn = load(a.scenario, a.set)
        check(scn, a.build)
    except ScenarioError as e:
        print(f"scenarios: {e}", file=sys.stderr)
        return 2
    print("\n".join(scn.shell_lines(root=ROOT, bindir=Path(a.build) / "bin")))
    return 0


if __name__ == "__main__":
    sys.exit(main())
