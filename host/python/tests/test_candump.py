"""rcs-log candump: a `candump -L` file (classic and CAN FD lines) decoded with
firmware/can/rcs.dbc into per-message tables. The frames are encoded here from
chosen values by cantools' encoder; the decode must give those values back to
the DBC's resolution, in bus order. (The firmware's own frames, from a HIL run
in the VM, go through the same command in tests/hil/test_hil_closed_loop.py.)"""
import cantools
import pandas as pd
import pytest

from conftest import ROOT
from test_log import rcs_log

DBC = ROOT / "firmware/can/rcs.dbc"


def signal_values(msg, k):
    """A value per signal inside its range, on its resolution grid."""
    out = {}
    for i, s in enumerate(msg.signals):
        lo = s.minimum if s.minimum is not None else 0
        hi = s.maximum if s.maximum is not None else lo + 10 * s.scale
        steps = int(round((hi - lo) / s.scale)) if s.scale else 0
        out[s.name] = lo + ((k * 7 + i * 3) % max(steps, 1)) * s.scale
    return out


def test_candump_decodes_to_the_encoded_values(tmp_path):
    db = cantools.database.load_file(str(DBC))
    names = ["ARM2_STATE_FD_2J", "ARM2_CMD_FD", "ARM2_STATE_1", "ARM2_CMD_0"]
    lines, sent = [], {n: [] for n in names}
    for k in range(30):
        for n in names:
            m = db.get_message_by_name(n)
            v = signal_values(m, k)
            data = m.encode(v, strict=False)
            sep = "##1" if m.is_fd else "#"
            lines.append(f"({1700000000 + len(lines) * 1e-4:.6f}) vcan0 {m.frame_id:03X}{sep}{data.hex().upper()}")
            sent[n].append(v)
    lines.append("(1700000001.000000) vcan0 7FF#00")  # an id the DBC does not have
    dump = tmp_path / "candump.log"
    dump.write_text("\n".join(lines) + "\n")
    for fmt, read in (("parquet", pd.read_parquet), ("csv", pd.read_csv)):
        p = rcs_log("candump", dump, "--dbc", DBC, "--to", fmt, "-o", tmp_path / fmt)
        assert p.returncode == 0, p.stderr
        assert "1 frames of ids not in the DBC skipped" in p.stdout
        for n in names:
            df = read(tmp_path / fmt / f"{n}.{fmt}")
            assert len(df) == 30
            assert list(df["frame"]) == sorted(df["frame"]) and df["frame"].iloc[0] == names.index(n)
            for s in db.get_message_by_name(n).signals:
                for k in range(30):
                    assert abs(df[s.name].iloc[k] - sent[n][k][s.name]) <= s.scale / 2 + 1e-12, (n, s.name, k)


def test_candump_bad_input(tmp_path):
    bad = tmp_path / "bad.log"
    bad.write_text("(1700000000.000000) vcan0 7FF#0011\nthis is not candump\n")
    p = rcs_log("candump", bad, "--dbc", DBC, "--to", "csv", "-o", tmp_path / "o")
    assert p.returncode == 1 and "bad.log:2: not a candump -L line" in p.stderr and p.stderr.count("\n") == 1
    short = tmp_path / "short.log"
    short.write_text("(1700000000.000000) vcan0 120#0011\n")
    p = rcs_log("candump", short, "--dbc", DBC, "--to", "csv", "-o", tmp_path / "o")
    assert p.returncode == 1 and "short.log:1: frame 0x120 does not decode as ARM2_STATE_1" in p.stderr
    p = rcs_log("candump", bad, "--dbc", tmp_path / "none.dbc", "--to", "csv")
    assert p.returncode == 1 and "no such DBC file" in p.stderr
    other = tmp_path / "other.log"
    other.write_text("(1700000000.000000) vcan0 7FF#0011\n")
    p = rcs_log("candump", other, "--dbc", DBC, "--to", "csv", "-o", tmp_path / "o")
    assert p.returncode == 1 and "no frame of" in p.stderr
    assert not (tmp_path / "o").exists()
