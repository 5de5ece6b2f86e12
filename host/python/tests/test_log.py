"""rcs.log and rcs-log on a real log: a short lockstep run of the two-link arm
(rcs-fw + rcs-sim + rcs-logger, as the integration tests make them), exported
and read back with independent readers (the mcap library, pandas/pyarrow),
and bad logs."""
import json
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from conftest import BUILD, ROOT
from rcs import lcmlog, log
from rcs.msg import arm_state_t

sys.path.insert(0, str(ROOT / "host/tools"))
import scenario  # noqa: E402

RCS_LOG = Path(sys.executable).with_name("rcs-log")


class Result:
    def __init__(self, returncode, stdout, stderr):
        self.returncode, self.stdout, self.stderr = returncode, stdout, stderr


def rcs_log(*args):
    """rcs-log in this process (the console script costs an interpreter start
    per call; test_console_script checks that one)."""
    import contextlib
    import io
    from rcs import log_cli
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = log_cli.main([str(a) for a in args])
        except SystemExit as e:
            rc = e.code
    return Result(rc, out.getvalue(), err.getvalue())


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    path = tmp_path_factory.mktemp("run") / "arm2.lcmlog"
    r = scenario.run_arm2_paper(path, "smc_pi_sat", "feasible", build=str(BUILD), duration_s=0.5)
    assert r["sim_rc"] == 0, r["sim_stderr"]
    return path


def raw_counts(path):
    """Messages per channel by the event reader alone (no decoding)."""
    counts = {}
    for ev in lcmlog.LogReader(str(path)):
        if ev.channel not in log.PROBE_CHANNELS:
            counts[ev.channel] = counts.get(ev.channel, 0) + 1
    return counts


def info(path):
    p = rcs_log("info", path, "--json")
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


def test_info(run):
    i = info(run)
    counts = raw_counts(run)
    assert {k: v["count"] for k, v in i["channels"].items()} == counts
    assert counts["ARM_STATE"] >= 400 and i["channels"]["ARM_STATE"]["type"] == "rcs.arm_state_t"
    assert i["channels"]["ARM_STATE"]["seq_gaps"] == 0
    assert i["ctrl_config"]["robot"] == "arm2" and i["ctrl_config"]["params"]["period_s"] == 0.001
    assert i["plant_config"]["source"] == "simulator"
    lat = i["latency_us"]["ARM_COMMAND"]
    assert lat["matched"] >= counts["ARM_COMMAND"] - 2 and 0 <= lat["p50"] <= lat["max"]
    text = rcs_log("info", run)
    assert text.returncode == 0 and "ARM_STATE" in text.stdout and "latency ARM_STATE -> ARM_COMMAND" in text.stdout


def test_arrays_and_frames_match_direct_decoding(run):
    r = log.read(run)
    direct = [arm_state_t.decode(ev.data) for ev in lcmlog.LogReader(str(run)) if ev.channel == "ARM_STATE"]
    a = r.arrays("ARM_STATE")
    np.testing.assert_array_equal(a["q_rad_1"], [m.q_rad[1] for m in direct])
    np.testing.assert_array_equal(a["seq"], [m.seq for m in direct])
    df = r.frame("ARM_STATE")
    assert list(df.columns[:5]) == ["log_time_us", "event_number", "seq", "t_us", "num_joints"]
    assert "tau_applied_nm_6" in df.columns and len(df) == len(direct)


def test_export_mcap_reads_back_with_the_mcap_library(run, tmp_path):
    from mcap.reader import make_reader
    out = tmp_path / "run.mcap"
    p = rcs_log("export", run, "--to", "mcap", "-o", out)
    assert p.returncode == 0, p.stderr
    counts, decoded = {}, {}
    with open(out, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert {s.encoding for s in summary.schemas.values()} == {"jsonschema"}
        assert {c.message_encoding for c in summary.channels.values()} == {"json"}
        for schema, channel, message in reader.iter_messages():
            body = json.loads(message.data)
            js = json.loads(schema.data)
            assert js["title"] == schema.name and set(body) == set(js["properties"]), channel.topic
            for k, spec in js["properties"].items():
                if spec["type"] == "array" and "minItems" in spec:
                    assert len(body[k]) == spec["minItems"], (channel.topic, k)
                if spec["type"] == "integer":
                    assert isinstance(body[k], int), (channel.topic, k)
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == "ARM_STATE":
                decoded.setdefault("q", []).append(body["q_rad"][0])
                decoded.setdefault("t", []).append(message.log_time)
    assert counts == raw_counts(run)
    direct = [(arm_state_t.decode(ev.data).q_rad[0], ev.timestamp_us * 1000)
              for ev in lcmlog.LogReader(str(run)) if ev.channel == "ARM_STATE"]
    assert decoded["q"] == [d[0] for d in direct] and decoded["t"] == [d[1] for d in direct]


def test_export_parquet_and_csv_counts_equal_info(run, tmp_path):
    i = info(run)
    for fmt, read in (("parquet", pd.read_parquet), ("csv", pd.read_csv)):
        out = tmp_path / fmt
        p = rcs_log("export", run, "--to", fmt, "-o", out)
        assert p.returncode == 0, p.stderr
        files = {f.stem: f for f in out.iterdir()}
        assert set(files) == set(i["channels"]), fmt
        for name, c in i["channels"].items():
            df = read(files[name])
            assert len(df) == c["count"], (fmt, name)
        st = read(files["ARM_STATE"])
        ref = log.read(run).arrays("ARM_STATE")["qd_rad_s_0"]
        np.testing.assert_array_equal(st["qd_rad_s_0"].to_numpy(), ref)


def test_plot(run, tmp_path):
    out = tmp_path / "q.png"
    p = rcs_log("plot", run, "ARM_STATE.q_rad", "ARM_COMMAND.tau_nm_0", "-o", out)
    assert p.returncode == 0, p.stderr
    assert "3 series" in p.stdout and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = rcs_log("plot", run, "ARM_STATE.nope", "-o", tmp_path / "x.png")
    assert bad.returncode == 1 and bad.stderr.count("\n") == 1 and "no numeric field nope" in bad.stderr


def write_log(path, events):
    hdr = struct.Struct(">Iqqii")
    with open(path, "wb") as f:
        for n, (ch, data) in enumerate(events):
            f.write(hdr.pack(lcmlog.SYNC_WORD, n, 1000 * n, len(ch), len(data)) + ch.encode() + data)


def test_bad_logs_one_line_exit_1_nothing_written(run, tmp_path):
    trunc = tmp_path / "trunc.lcmlog"
    trunc.write_bytes(run.read_bytes()[:60000])
    foreign = tmp_path / "foreign.lcmlog"
    write_log(foreign, [("POSE", b"\x12\x34\x56\x78\x9a\xbc\xde\xf0" + bytes(40))] * 3)
    empty = tmp_path / "empty.lcmlog"
    empty.write_bytes(b"")
    probes = tmp_path / "probes.lcmlog"
    write_log(probes, [("LCM_SELF_TEST", b"lcm self test"), ("LOGGER_PROBE", b"probe")])
    garbage = tmp_path / "garbage.lcmlog"
    garbage.write_bytes(b"this is not an LCM log at all" * 10)
    cases = {trunc: "truncated last event", foreign: "another type set", empty: "empty log file",
             probes: "no messages", garbage: "bad sync word", tmp_path / "missing.lcmlog": "no such log file"}
    for path, why in cases.items():
        for args in (("info", path), ("export", path, "--to", "mcap", "-o", tmp_path / "o.mcap"),
                     ("export", path, "--to", "parquet", "-o", tmp_path / "o_parquet")):
            p = rcs_log(*args)
            assert p.returncode == 1, (args, p.stdout, p.stderr)
            assert p.stderr.count("\n") == 1 and why in p.stderr and "Traceback" not in p.stderr, (args, p.stderr)
    assert sorted(f.name for f in tmp_path.iterdir()) == sorted(f.name for f in cases if f.exists())
    # Partial only when asked, and then it says so.
    p = rcs_log("export", trunc, "--to", "csv", "-o", tmp_path / "part", "--allow-truncated")
    assert p.returncode == 0 and "PARTIAL" in p.stdout
    assert "truncated" in (tmp_path / "part" / "PARTIAL.txt").read_text()


def test_console_script(run):
    p = subprocess.run([str(RCS_LOG), "info", str(run)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and "rcs.arm_state_t" in p.stdout, p.stderr
    p = subprocess.run([str(RCS_LOG), "info", str(run) + ".missing"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 1 and p.stderr.startswith("rcs-log: ") and p.stderr.count("\n") == 1


def test_help_and_bad_arguments():
    p = rcs_log("--help")
    assert p.returncode == 0 and "candump" in p.stdout and "export" in p.stdout
    assert rcs_log("export", "x.lcmlog", "--to", "xls").returncode == 2
