"""The run log as analyze_run.py reads it: the generated LCM Python bindings
(loaded from a gen dir under private module names), the channels a run's log
carries and their types, and the log decoded into messages per channel with
what went wrong (wrong fingerprints, undecodable bodies, a truncated tail).
Fixed-size messages are decoded by lcmfixed.py, the others by lcm-gen's code."""
import importlib.util
import sys
import warnings
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "python" / "rcs"))
from lcmfixed import fixed_decoder, parse_lcm  # noqa: E402
from lcmlog import LogReader  # noqa: E402

REPO_ROOT = Path(__file__).resolve().parents[2]
DEFAULT_GEN = REPO_ROOT / "build" / "gen" / "py"
PACKAGE = "rcs"
CHANNEL_TYPES = {
    "ARM_STATE": "arm_state_t", "ARM_TRUTH": "arm_state_t",
    "ARM_COMMAND": "arm_command_t", "ARM_SETPOINT": "arm_setpoint_t",
    "CTRL_STATUS": "controller_status_t", "CTRL_CONFIG": "param_set_t",
    "PLANT_CONFIG": "param_set_t", "SIM_STATUS": "sim_status_t",
    "TENDON_COMMAND": "tendon_command_t", "TENDON_SETPOINT": "tendon_setpoint_t",
}


class AnalysisError(Exception):
    pass


# ---------------------------------------------------------------- bindings

_bindings = {}
_type_names = {}       # generated class -> "package.type"


def load_bindings(gen_dir=None):
    """{fingerprint: class} over every package in gen_dir, and {type name: class}
    of package rcs. Loaded under private module names so that several gen dirs
    (or an unrelated `rcs` module) can coexist in one process."""
    gen_dir = Path(gen_dir or DEFAULT_GEN).resolve()
    if gen_dir in _bindings:
        return _bindings[gen_dir]
    hint = (f"generate them with `make build/gen/.stamp` in {REPO_ROOT} "
            f"or `lcm-gen -p --ppath {gen_dir} lcmtypes/*.lcm`")
    if not (gen_dir / PACKAGE / "__init__.py").is_file():
        raise AnalysisError(f"no generated LCM Python bindings in {gen_dir} (no {PACKAGE}/__init__.py); {hint}")
    by_fp, by_name = {}, {}
    for init in sorted(gen_dir.glob("*/__init__.py")):
        pkg = init.parent.name
        name = f"_lcmgen{len(_bindings)}_{pkg}"
        spec = importlib.util.spec_from_file_location(name, init, submodule_search_locations=[str(init.parent)])
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        try:
            spec.loader.exec_module(module)
        except Exception as e:
            raise AnalysisError(f"cannot import generated bindings {init}: {e}; {hint}") from None
        for attr, cls in vars(module).items():
            if isinstance(cls, type) and hasattr(cls, "_get_packed_fingerprint"):
                by_fp[cls._get_packed_fingerprint()] = cls
                _type_names[cls] = f"{pkg}.{attr}"
                if pkg == PACKAGE:
                    by_name[attr] = cls
    missing = sorted(set(CHANNEL_TYPES.values()) - set(by_name))
    if missing:
        raise AnalysisError(f"bindings in {gen_dir} lack {', '.join(PACKAGE + '.' + m for m in missing)}; "
                            f"re-{hint}")
    _bindings[gen_dir] = (by_fp, by_name)
    return by_fp, by_name


_decoders = {}


def _decoder(cls):
    """cls's decode: one struct.unpack a message when lcmtypes/ lays it out
    with a fixed size (lcmfixed.py), else lcm-gen's."""
    if cls not in _decoders:
        lcm = REPO_ROOT / "lcmtypes" / f"{cls.__name__}.lcm"
        fields = parse_lcm(lcm.read_text()).get(cls.__name__) if lcm.is_file() else None
        _decoders[cls] = fixed_decoder(cls, fields) or cls.decode
    return _decoders[cls]


def _type_name(cls):
    return _type_names.get(cls, "unknown type")


# ---------------------------------------------------------------- metrics


def read_log(path, gen_dir=None, strict=True, progress=None):
    """Decode the known channels. Returns ({channel: [messages]}, log_info)."""
    by_fp, by_name = load_bindings(gen_dir)
    expected = {ch: by_name[t] for ch, t in CHANNEL_TYPES.items()}
    msgs = {ch: [] for ch in CHANNEL_TYPES}
    counts, errors, others = Counter(), {}, {}
    reader = LogReader(path, strict=strict, progress=progress)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")   # a truncated tail is reported via reader.truncated
        for ev in reader:
            counts[ev.channel] += 1
            cls = by_fp.get(ev.data[:8])
            if ev.channel not in expected:
                others.setdefault(ev.channel, _type_name(cls))
                continue
            if cls is not expected[ev.channel]:
                err = errors.setdefault(ev.channel, dict(wrong_fingerprint=0, undecodable=0, first_fingerprint=None))
                err["wrong_fingerprint"] += 1
                err["first_fingerprint"] = err["first_fingerprint"] or ev.data[:8].hex()
                continue
            try:
                msgs[ev.channel].append(_decoder(cls)(ev.data))
            except Exception:                 # struct.error etc. on a garbled body
                err = errors.setdefault(ev.channel, dict(wrong_fingerprint=0, undecodable=0, first_fingerprint=None))
                err["undecodable"] += 1
    info = {"events": reader.events_read, "bytes": reader.size, "channels": dict(counts),
            "other_channels": others, "self_test_skipped": reader.self_test_skipped,
            "event_number_gaps": [list(g) for g in reader.event_number_gaps],
            "truncated": reader.truncated, "decode_errors": errors}
    for ch, err in errors.items():
        err["expected_type"] = _type_name(expected[ch])
        err["first_fingerprint_type"] = (_type_name(by_fp.get(bytes.fromhex(err["first_fingerprint"])))
                                         if err["first_fingerprint"] else None)
    return msgs, info


def decode_error_text(ch, err):
    """One line of a channel's decode errors (read_log's log_info["decode_errors"])."""
    parts = []
    if err["wrong_fingerprint"]:
        stale = " - stale bindings?" if err["first_fingerprint_type"] == "unknown type" else ""
        parts.append(f"{err['wrong_fingerprint']} with wrong fingerprint (first 0x{err['first_fingerprint']}, "
                     f"{err['first_fingerprint_type']}; expected {err['expected_type']}{stale})")
    if err["undecodable"]:
        parts.append(f"{err['undecodable']} undecodable")
    return f"{ch}: " + ", ".join(parts)
