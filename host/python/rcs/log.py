"""LCM logs of the stack as numpy arrays and pandas DataFrames.

    from rcs import log
    run = log.read("out/arm2/pi_sat.lcmlog")
    run.channels["ARM_STATE"].count
    run.arrays("ARM_STATE")["q_rad_0"]      # numpy, one value per message
    run.frame("ARM_COMMAND")                # pandas: log_time_us, event_number, seq, ..., tau_nm_0..6
    run.info()                              # counts, rates, gaps, configuration, latency

Events come from rcs.lcmlog (the project's one log reader, which skips
LCM_SELF_TEST); messages are decoded by the lcm-gen Python types of lcmtypes/
installed as rcs.msg, chosen by each message's fingerprint. Fixed-size arrays
become one column per element (q_rad_0 .. q_rad_6); variable-length arrays
(param_set_t's names and values) stay one column of lists. A message whose
fingerprint is none of those types (a log of another type set) is an error.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional

import numpy as np

from . import msg as _msg
from .lcmlog import LogError, LogReader

__all__ = ["read", "Log", "Channel", "LogError", "types", "json_schema"]

# Start-up probes that carry no message: the scenario harness's check that the
# logger listens (host/tools/scenario.py). Skipped and counted, as the reader
# skips LCM_SELF_TEST.
PROBE_CHANNELS = ("LOGGER_PROBE",)

_MSG_DIR = Path(_msg.__file__).resolve().parent
_INT = {"int8_t", "int16_t", "int32_t", "int64_t", "byte"}
_NUM = {"float", "double"}


@dataclass
class FieldSpec:
    name: str
    type: str           # LCM primitive type
    dims: List[object]  # per dimension an int (fixed) or the name of the length field


def _parse_lcm(text: str) -> Dict[str, List[FieldSpec]]:
    """struct name -> fields, from one .lcm file (primitive fields only, as ours)."""
    text = re.sub(r"//[^\n]*|/\*.*?\*/", "", text, flags=re.S)
    out = {}
    for name, body in re.findall(r"struct\s+(\w+)\s*\{(.*?)\}", text, flags=re.S):
        fields = []
        for decl in body.split(";"):
            decl = decl.strip()
            if not decl or decl.startswith("const"):
                continue
            m = re.fullmatch(r"(\w+)\s+(\w+)((?:\s*\[\s*\w+\s*\])*)", decl)
            if not m:
                raise ValueError(f"cannot read LCM field declaration '{decl}'")
            dims = [int(d) if d.isdigit() else d for d in re.findall(r"\[\s*(\w+)\s*\]", m.group(3))]
            fields.append(FieldSpec(m.group(2), m.group(1), dims))
        out[name] = fields
    return out


def types():
    """{fingerprint bytes: (class, 'rcs.type_t', [FieldSpec])} of the installed message types."""
    global _TYPES
    if _TYPES is None:
        specs = {}
        for f in sorted(_MSG_DIR.glob("*.lcm")):
            specs.update(_parse_lcm(f.read_text()))
        _TYPES = {}
        for name in dir(_msg):
            cls = getattr(_msg, name)
            if isinstance(cls, type) and hasattr(cls, "_get_packed_fingerprint"):
                if name not in specs:
                    raise ValueError(f"rcs.msg.{name} has no .lcm declaration in {_MSG_DIR}")
                _TYPES[cls._get_packed_fingerprint()] = (cls, f"rcs.{name}", specs[name])
    return _TYPES


_TYPES = None


def json_schema(type_name: str) -> dict:
    """The JSON Schema of one message type (rcs.arm_state_t): the structure the
    MCAP export writes, with field types and fixed array lengths."""
    for _, tname, spec in types().values():
        if tname == type_name:
            props = {}
            for f in spec:
                s = {"type": "integer" if f.type in _INT else "number" if f.type in _NUM else
                     "boolean" if f.type == "boolean" else "string"}
                for d in reversed(f.dims):
                    s = {"type": "array", "items": s}
                    if isinstance(d, int):
                        s["minItems"] = s["maxItems"] = d
                props[f.name] = s
            return {"$schema": "https://json-schema.org/draft/2020-12/schema", "title": type_name, "type": "object",
                    "properties": props, "required": [f.name for f in spec], "additionalProperties": False}
    raise KeyError(type_name)


@dataclass
class Channel:
    name: str
    type_name: str
    log_time_us: np.ndarray          # the logger's receive time of each message
    event_number: np.ndarray
    columns: Dict[str, np.ndarray]   # flattened fields, in declaration order
    messages: list = field(repr=False, default_factory=list)  # the decoded objects (keep_messages=True)

    @property
    def count(self) -> int:
        return len(self.log_time_us)

    @property
    def rate_hz(self) -> float:
        t = self.log_time_us
        return (len(t) - 1) / ((t[-1] - t[0]) * 1e-6) if len(t) > 1 and t[-1] > t[0] else math.nan

    def seq_gaps(self) -> int:
        """Messages missing by the channel's own `seq` counter (0 without one)."""
        s = self.columns.get("seq")
        if s is None or len(s) < 2:
            return 0
        d = np.diff(s)
        return int(np.sum(d[d > 1] - 1))


@dataclass
class Log:
    path: str
    size: int
    channels: Dict[str, Channel]
    event_number_gaps: list
    self_test_skipped: int           # LCM_SELF_TEST and start-up probes
    truncated: Optional[str]         # set only with strict=False on a cut last event
    events: int

    def arrays(self, channel: str) -> Dict[str, np.ndarray]:
        c = self._channel(channel)
        return {"log_time_us": c.log_time_us, "event_number": c.event_number, **c.columns}

    def frame(self, channel: str):
        """One channel as a pandas DataFrame (log_time_us, event_number, then the fields)."""
        import pandas as pd
        return pd.DataFrame(self.arrays(channel))

    def _channel(self, channel):
        if channel not in self.channels:
            raise KeyError(f"no channel {channel} in {self.path} (channels: {', '.join(sorted(self.channels))})")
        return self.channels[channel]

    def config(self, channel: str) -> Optional[dict]:
        """The last param_set_t of CTRL_CONFIG / PLANT_CONFIG as {source, robot, kind, params}."""
        c = self.channels.get(channel)
        if c is None or not c.count:
            return None
        i = c.count - 1
        return {"source": c.columns["source"][i], "robot": c.columns["robot"][i], "kind": c.columns["kind"][i],
                "params": dict(zip(c.columns["names"][i], c.columns["values"][i]))}

    def latency_us(self) -> Optional[dict]:
        """State-to-command latency: the logger's time of each command minus that
        of the ARM_STATE whose seq the command answers (state_seq)."""
        st = self.channels.get("ARM_STATE")
        if st is None or "seq" not in st.columns:
            return None
        when = dict(zip(st.columns["seq"].tolist(), st.log_time_us.tolist()))
        out = {}
        for name in ("ARM_COMMAND", "TENDON_COMMAND"):
            c = self.channels.get(name)
            if c is None or "state_seq" not in c.columns:
                continue
            lat = np.array([t - when[s] for s, t in zip(c.columns["state_seq"].tolist(), c.log_time_us.tolist())
                            if s in when], dtype=float)
            if len(lat):
                out[name] = {"matched": len(lat), "p50": float(np.percentile(lat, 50)),
                             "p99": float(np.percentile(lat, 99)), "max": float(lat.max())}
        return out or None

    def info(self) -> dict:
        return {
            "path": self.path, "bytes": self.size, "events": self.events, "self_test_skipped": self.self_test_skipped,
            "event_number_gaps": len(self.event_number_gaps), "truncated": self.truncated,
            "channels": {n: {"type": c.type_name, "count": c.count, "rate_hz": c.rate_hz, "seq_gaps": c.seq_gaps()}
                         for n, c in sorted(self.channels.items())},
            "ctrl_config": self.config("CTRL_CONFIG"), "plant_config": self.config("PLANT_CONFIG"),
            "latency_us": self.latency_us(),
        }


def _flatten(spec: List[FieldSpec], msg, row: list):
    for f in spec:
        v = getattr(msg, f.name)
        if f.dims and all(isinstance(d, int) for d in f.dims):
            row.extend(np.asarray(v).ravel().tolist())
        else:
            row.append(v)


def _column_names(spec: List[FieldSpec]) -> List[str]:
    names = []
    for f in spec:
        if f.dims and all(isinstance(d, int) for d in f.dims):
            for idx in np.ndindex(*f.dims):
                names.append(f.name + "".join(f"_{i}" for i in idx))
        else:
            names.append(f.name)
    return names


def read(path, strict: bool = True, keep_messages: bool = False) -> Log:
    """Reads and decodes a whole log. Raises LogError for a missing, empty,
    corrupt or (strict) truncated log and for a message of an unknown type."""
    reader = LogReader(path, strict=strict)
    by_fp = types()
    rows: Dict[str, list] = {}
    meta: Dict[str, tuple] = {}
    times: Dict[str, list] = {}
    numbers: Dict[str, list] = {}
    kept: Dict[str, list] = {}
    probes = 0
    for ev in reader:
        if ev.channel in PROBE_CHANNELS:
            probes += 1
            continue
        t = by_fp.get(ev.data[:8])
        if t is None:
            raise LogError(reader.path, None, f"channel {ev.channel}: message fingerprint 0x{ev.data[:8].hex()} is none "
                                              f"of the rcs types (a log of another type set?)")
        cls, tname, spec = t
        if ev.channel in meta and meta[ev.channel][1] != tname:
            raise LogError(reader.path, None, f"channel {ev.channel} carries both {meta[ev.channel][1]} and {tname}")
        try:
            m = cls.decode(ev.data)
        except Exception as e:  # noqa: BLE001  (a body that does not decode: corrupt)
            raise LogError(reader.path, None, f"event {ev.event_number} on {ev.channel}: cannot decode as {tname}: {e}")
        meta.setdefault(ev.channel, (cls, tname, spec))
        row = []
        _flatten(spec, m, row)
        rows.setdefault(ev.channel, []).append(row)
        times.setdefault(ev.channel, []).append(ev.timestamp_us)
        numbers.setdefault(ev.channel, []).append(ev.event_number)
        if keep_messages:
            kept.setdefault(ev.channel, []).append(m)
    if reader.events_read == probes:
        raise LogError(reader.path, None, "no messages in the log (only start-up probes)"
                       if reader.self_test_skipped or probes else "no messages in the log")
    channels = {}
    for name, (cls, tname, spec) in meta.items():
        cols = _column_names(spec)
        data = list(zip(*rows[name]))
        columns = {}
        for cname, values in zip(cols, data):
            if isinstance(values[0], (list, tuple, str)):
                arr = np.empty(len(values), dtype=object)
                for i, v in enumerate(values):
                    arr[i] = v if isinstance(v, str) else list(v)
            else:
                arr = np.asarray(values)
            columns[cname] = arr
        channels[name] = Channel(name, tname, np.asarray(times[name], dtype=np.int64),
                                 np.asarray(numbers[name], dtype=np.int64), columns, kept.get(name, []))
    return Log(reader.path, reader.size, channels, reader.event_number_gaps, reader.self_test_skipped + probes,
               reader.truncated, reader.events_read - probes)
