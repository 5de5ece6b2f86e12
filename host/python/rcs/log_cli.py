"""rcs-log: the stack's LCM logs (and candump logs of its CAN bus) in the tools
people already use.

  rcs-log info LOG                                 channels, counts, rates, gaps, configuration, latency
  rcs-log export LOG --to mcap|parquet|csv [-o OUT]  MCAP with JSON Schema channels (Foxglove), or one
                                                   Parquet / CSV file per channel in the folder OUT
  rcs-log plot LOG CHANNEL.FIELD ... [-o PNG]       time series (FIELD: a column such as q_rad_0, or an
                                                   array field such as q_rad for all its joints)
  rcs-log candump FILE.log --dbc DBC --to parquet|csv [-o OUT]
                                                   a `candump -L` file decoded with the DBC (cantools),
                                                   one table per CAN message

A log that is missing, empty, truncated, corrupt or of another type set is one
line on stderr and exit status 1; nothing is written then. --allow-truncated
exports what precedes a cut last event and says so (stdout, the MCAP metadata
record `rcs-log`, or PARTIAL.txt in the output folder). Bad arguments: exit 2.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import sys
from pathlib import Path

# name, help, options: (flags, argparse keywords). The one table that drives
# the parser, its defaults and --help.
COMMANDS = [
    ("info", "channels, counts, rates, gaps, CTRL_CONFIG/PLANT_CONFIG and the state-to-command latency", [
        (("log",), dict(help="LCM log file")),
        (("--json",), dict(action="store_true", help="print the summary as JSON")),
        (("--allow-truncated",), dict(action="store_true", help="summarise what precedes a cut last event")),
    ]),
    ("export", "export to MCAP (JSON Schema + JSON messages), Parquet or CSV", [
        (("log",), dict(help="LCM log file")),
        (("--to",), dict(required=True, choices=["mcap", "parquet", "csv"], help="output format")),
        (("-o", "--out"), dict(default=None, help="output: a .mcap file, or a folder for parquet/csv "
                                                  "(default: next to the log, LOG.mcap or LOG_parquet/ LOG_csv/)")),
        (("--allow-truncated",), dict(action="store_true", help="export what precedes a cut last event "
                                                                "(the output says it is partial)")),
    ]),
    ("plot", "plot fields against the log time into a PNG", [
        (("log",), dict(help="LCM log file")),
        (("fields",), dict(nargs="+", metavar="CHANNEL.FIELD", help="e.g. ARM_STATE.q_rad ARM_COMMAND.tau_nm_0")),
        (("-o", "--out"), dict(default=None, help="PNG file (default LOG.png)")),
    ]),
    ("candump", "decode a `candump -L` file with a DBC (cantools) into one table per message", [
        (("candump",), dict(help="candump -L log file")),
        (("--dbc",), dict(required=True, help="DBC file, e.g. firmware/can/rcs.dbc")),
        (("--to",), dict(required=True, choices=["parquet", "csv"], help="output format")),
        (("-o", "--out"), dict(default=None, help="output folder (default FILE_parquet/ or FILE_csv/)")),
    ]),
]


class Failure(Exception):
    """One line for stderr, exit status 1."""


def parser():
    ap = argparse.ArgumentParser(prog="rcs-log", description=__doc__.split("\n\n")[0],
                                 epilog=__doc__.split("\n\n", 1)[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, help_, options in COMMANDS:
        p = sub.add_parser(name, help=help_, description=help_)
        for flags, kw in options:
            p.add_argument(*flags, **kw)
    return ap


def read_log(path, allow_truncated=False, keep_messages=False):
    import warnings
    from . import log
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return log.read(path, strict=not allow_truncated, keep_messages=keep_messages)
        except log.LogError as e:
            raise Failure(str(e)) from None


# ---- info ----------------------------------------------------------------------

def cmd_info(a):
    run = read_log(a.log, a.allow_truncated)
    info = run.info()
    if a.json:
        print(json.dumps(info, indent=1, default=str))
        return
    print(f"{info['path']}: {info['events']} messages, {info['bytes']} bytes, "
          f"{info['self_test_skipped']} self-test/probe events skipped, {info['event_number_gaps']} event-number gaps")
    if info["truncated"]:
        print(f"PARTIAL: {info['truncated']}")
    print(f"{'channel':<16} {'type':<26} {'count':>8} {'rate_hz':>9} {'seq_gaps':>8}")
    for name, c in info["channels"].items():
        rate = "-" if math.isnan(c["rate_hz"]) else f"{c['rate_hz']:.1f}"
        print(f"{name:<16} {c['type']:<26} {c['count']:>8} {rate:>9} {c['seq_gaps']:>8}")
    for key in ("ctrl_config", "plant_config"):
        cfg = info[key]
        if cfg:
            params = ", ".join(f"{k}={v:g}" for k, v in cfg["params"].items())
            print(f"{key.upper()}: {cfg['source']} {cfg['robot']} {cfg['kind']}: {params}")
    for name, lat in (info["latency_us"] or {}).items():
        print(f"latency ARM_STATE -> {name}: p50 {lat['p50']:.0f} us, p99 {lat['p99']:.0f} us, "
              f"max {lat['max']:.0f} us ({lat['matched']} matched)")


# ---- export ----------------------------------------------------------------------

def _json_value(v):
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, (list, tuple)):
        return [_json_value(x) for x in v]
    if isinstance(v, bytes):
        return list(v)
    return v


def _default_out(path, fmt):
    p = Path(path)
    return p.with_suffix(".mcap") if fmt == "mcap" else p.with_name(f"{p.stem}_{fmt}")


def _commit(tmp: Path, out: Path):
    """Moves a finished export into place (an export is whole or absent)."""
    if out.is_dir():
        shutil.rmtree(out)
    elif out.exists():
        out.unlink()
    os.replace(tmp, out)


def _discard(tmp: Path):
    if tmp.is_dir():
        shutil.rmtree(tmp, ignore_errors=True)
    elif tmp.exists():
        tmp.unlink()


def export_mcap(run, out: Path, partial):
    from mcap.writer import Writer
    from . import log
    tmp = out.with_name(out.name + ".tmp")
    with open(tmp, "wb") as f:
        w = Writer(f)
        w.start(profile="", library="rcs-log")
        ids, specs = {}, {}
        for _, tname, spec in log.types().values():
            specs[tname] = spec
        for name, c in sorted(run.channels.items()):
            schema = log.json_schema(c.type_name)
            sid = w.register_schema(name=c.type_name, encoding="jsonschema", data=json.dumps(schema).encode())
            ids[name] = w.register_channel(topic=name, message_encoding="json", schema_id=sid)
        events = sorted((int(t), int(n), name, m) for name, c in run.channels.items()
                        for t, n, m in zip(c.log_time_us, c.event_number, c.messages))
        for t, n, name, m in events:
            body = {f.name: _json_value(getattr(m, f.name)) for f in specs[run.channels[name].type_name]}
            w.add_message(ids[name], log_time=t * 1000, publish_time=t * 1000, sequence=n & 0xFFFFFFFF,
                          data=json.dumps(body, allow_nan=False).encode())
        w.add_metadata("rcs-log", {"source": str(run.path), "partial": partial or ""})
        w.finish()
    _commit(tmp, out)
    return len(events)


def export_tables(run, out: Path, fmt, partial):
    tmp = out.with_name(out.name + ".tmp")
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir(parents=True)
    total = 0
    for name in sorted(run.channels):
        df = run.frame(name)
        total += len(df)
        if fmt == "parquet":
            df.to_parquet(tmp / f"{name}.parquet", index=False)
        else:
            for col in df.columns:
                if df[col].dtype == object and len(df) and isinstance(df[col].iloc[0], (list, tuple)):
                    df[col] = [json.dumps(_json_value(v)) for v in df[col]]
            df.to_csv(tmp / f"{name}.csv", index=False)
    if partial:
        (tmp / "PARTIAL.txt").write_text(partial + "\n")
    _commit(tmp, out)
    return total


def cmd_export(a):
    run = read_log(a.log, a.allow_truncated, keep_messages=a.to == "mcap")
    out = Path(a.out) if a.out else _default_out(a.log, a.to)
    partial = f"PARTIAL: {run.truncated}" if run.truncated else None
    try:
        n = export_mcap(run, out, partial) if a.to == "mcap" else export_tables(run, out, a.to, partial)
    except OSError as e:
        raise Failure(f"{out}: cannot write: {e.strerror or e}") from None
    finally:
        _discard(out.with_name(out.name + ".tmp"))
    print(f"{out}: {n} messages on {len(run.channels)} channels ({a.to})" + (f"; {partial}" if partial else ""))


# ---- plot --------------------------------------------------------------------------

def cmd_plot(a):
    run = read_log(a.log)
    series = []
    for spec in a.fields:
        if "." not in spec:
            raise Failure(f"'{spec}' is not CHANNEL.FIELD")
        ch, fld = spec.split(".", 1)
        if ch not in run.channels:
            raise Failure(f"no channel {ch} in {a.log} (channels: {', '.join(sorted(run.channels))})")
        c = run.channels[ch]
        cols = [fld] if fld in c.columns else [k for k in c.columns if k.startswith(fld + "_") and k[len(fld) + 1:].isdigit()]
        if "num_joints" in c.columns and len(cols) > 1:
            cols = cols[:int(c.columns["num_joints"].max())]
        if not cols or c.columns[cols[0]].dtype == object:
            raise Failure(f"{ch} has no numeric field {fld} (fields: {', '.join(c.columns)})")
        t0 = min(x.log_time_us[0] for x in run.channels.values())
        series += [(f"{ch}.{k}", (c.log_time_us - t0) * 1e-6, c.columns[k]) for k in cols]
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for label, t, v in series:
        ax.plot(t, v, label=label, lw=0.9)
    ax.set_xlabel("log time (s)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(Path(a.log).name)
    out = Path(a.out) if a.out else Path(a.log).with_suffix(".png")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"{out}: {len(series)} series")


# ---- candump -----------------------------------------------------------------------

def parse_candump_line(line, path, lineno):
    """`(1700000000.123456) vcan0 123#DEADBEEF` (CAN FD: 123##<flags>DATA) -> (t, iface, id, data)."""
    parts = line.split()
    try:
        stamp, iface, frame = parts
        t = float(stamp.strip("()"))
        if "##" in frame:
            ident, rest = frame.split("##")
            data = bytes.fromhex(rest[1:])
        else:
            ident, rest = frame.split("#")
            if rest.startswith("R"):
                raise ValueError("remote frame")
            data = bytes.fromhex(rest)
        return t, iface, int(ident, 16), data
    except ValueError:
        raise Failure(f"{path}:{lineno}: not a candump -L line: {line.strip()[:60]!r}") from None


def cmd_candump(a):
    try:
        import cantools
    except ImportError:
        raise Failure("candump needs cantools: pip install 'rcs[can]'") from None
    import pandas as pd
    try:
        db = cantools.database.load_file(a.dbc)
    except FileNotFoundError:
        raise Failure(f"{a.dbc}: no such DBC file") from None
    except Exception as e:  # noqa: BLE001  (cantools raises several parse error types)
        raise Failure(f"{a.dbc}: not a DBC cantools can read: {str(e).splitlines()[0]}") from None
    try:
        lines = Path(a.candump).read_text().splitlines()
    except FileNotFoundError:
        raise Failure(f"{a.candump}: no such candump file") from None
    except UnicodeDecodeError:
        raise Failure(f"{a.candump}: not a text candump -L file") from None
    tables, unknown, frame = {}, 0, 0
    for i, line in enumerate(lines, 1):
        if not line.strip():
            continue
        t, iface, ident, data = parse_candump_line(line, a.candump, i)
        frame += 1
        try:
            m = db.get_message_by_frame_id(ident)
        except KeyError:
            unknown += 1
            continue
        try:
            v = m.decode(data, decode_choices=False)
        except Exception as e:  # noqa: BLE001
            raise Failure(f"{a.candump}:{i}: frame 0x{ident:X} does not decode as {m.name}: {e}") from None
        # frame: the frame's index in the file (bus order across the tables).
        tables.setdefault(m.name, []).append({"frame": frame - 1, "time_s": t, "interface": iface, **v})
    if not tables:
        raise Failure(f"{a.candump}: no frame of {a.dbc} in it ({unknown} frames of other ids)")
    out = Path(a.out) if a.out else Path(a.candump).with_name(f"{Path(a.candump).stem}_{a.to}")
    tmp = out.with_name(out.name + ".tmp")
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir(parents=True)
    for name, rows in sorted(tables.items()):
        df = pd.DataFrame(rows)
        if a.to == "parquet":
            df.to_parquet(tmp / f"{name}.parquet", index=False)
        else:
            df.to_csv(tmp / f"{name}.csv", index=False)
    _commit(tmp, out)
    counts = ", ".join(f"{k} {len(v)}" for k, v in sorted(tables.items()))
    print(f"{out}: {counts}" + (f"; {unknown} frames of ids not in the DBC skipped" if unknown else ""))


def main(argv=None):
    a = parser().parse_args(argv)
    try:
        {"info": cmd_info, "export": cmd_export, "plot": cmd_plot, "candump": cmd_candump}[a.command](a)
    except Failure as e:
        print(f"rcs-log: {e}", file=sys.stderr)
        return 1
    except BrokenPipeError:
        return 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
