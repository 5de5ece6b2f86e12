"""Tests of the LCM log reader (host/python/rcs/lcmlog.py) and the run analysis
(host/tools/analyze_run.py) on synthetic logs with known signals, written here
in the exact lcm-logger format. Run: /usr/bin/python3 -m pytest tests/integration
"""
import json
import shutil
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
TOOLS = REPO / "host" / "tools"
sys.path.insert(0, str(TOOLS))
sys.path.insert(0, str(REPO / "host" / "python" / "rcs"))
import analyze_run as ar  # noqa: E402
import lcmfixed  # noqa: E402
import lcmlog  # noqa: E402

FS = 1000.0


# ---------------------------------------------------------------- log writing

def event_bytes(number, timestamp_us, channel, data):
    ch = channel.encode()
    return struct.pack(">Iqqii", 0xEDA1DA01, number, timestamp_us, len(ch), len(data)) + ch + data


def write_log(path, events, first_number=0):
    """events: (channel, data) or (number, timestamp_us, channel, data)."""
    with open(path, "wb") as f:
        for i, ev in enumerate(events):
            if len(ev) == 2:
                ev = (first_number + i, 1_700_000_000_000_000 + 1000 * i) + tuple(ev)
            f.write(event_bytes(*ev))
    return path


@pytest.fixture(scope="session")
def gen_dir(tmp_path_factory):
    """Bindings generated from the repo's .lcm files, as the build does."""
    if shutil.which("lcm-gen") is None:
        pytest.fail("lcm-gen not found (Debian package liblcm-bin)")
    out = tmp_path_factory.mktemp("gen")
    subprocess.run(["lcm-gen", "-p", "--ppath", str(out)] + sorted(map(str, (REPO / "lcmtypes").glob("*.lcm"))),
                   check=True, capture_output=True)
    return out


@pytest.fixture(scope="session")
def rcs(gen_dir):
    return ar.load_bindings(gen_dir)[1]


def pad7(v):
    return [float(x) for x in v] + [0.0] * (7 - len(v))


def param_set(rcs, source, kind, params, robot="arm2"):
    m = rcs["param_set_t"]()
    m.source, m.robot, m.kind = source, robot, kind
    m.names, m.values = list(params), [float(v) for v in params.values()]
    m.num_params = len(params)
    return m.encode()


def run_events(rcs, e_fn, u_fn, duration=3.0, kind="smc_sat", K=12.5, gain_mode=1, truth=True,
               drop=(), t_offset_us=0, sensed_offset=0.0, state="running", fault=""):
    """Events of a synthetic 2-joint run: e(t) = e_fn(k, t), u(t) = u_fn(t) at ticks
    k (t = k ms + t_offset_us), ticks in `drop` lost. The sensed state is off by
    sensed_offset so a test can tell which state the analysis used."""
    ev = [("CTRL_CONFIG", param_set(rcs, "firmware", kind, {
              "alpha": 0.1, "C_1": 5, "C_2": 5, "K_1": K, "K_2": K + 1, "gain_mode": gain_mode,
              "period_s": 0.001, "traj_tf_s": 3.0})),
          ("PLANT_CONFIG", param_set(rcs, "simulator", "plant", {"payload_mass_kg": 0.147}))]
    n = int(round(duration * FS)) + 1
    for k in range(n):
        if k in drop:
            continue
        t_us = k * 1000 + t_offset_us
        t = t_us * 1e-6
        q_d = [0.5 * t, -0.2 * t]
        e = e_fn(k, t)
        q = [q_d[j] - e[j] for j in range(2)]
        for ch, off in (("ARM_STATE", sensed_offset), ("ARM_TRUTH", 0.0)):
            if ch == "ARM_TRUTH" and not truth:
                continue
            s = rcs["arm_state_t"]()
            s.seq, s.t_us, s.num_joints = k, t_us, 2
            s.q_rad, s.qd_rad_s, s.tau_applied_nm = pad7([x + off for x in q]), pad7([]), pad7([])
            ev.append((ch, s.encode()))
        sp = rcs["arm_setpoint_t"]()
        sp.seq, sp.state_seq, sp.t_us, sp.num_joints = k, k, t_us, 2
        sp.q_rad, sp.qd_rad_s, sp.qdd_rad_s2, sp.s, sp.rho = pad7(q_d), pad7([]), pad7([]), pad7([]), pad7([])
        ev.append(("ARM_SETPOINT", sp.encode()))
        c = rcs["arm_command_t"]()
        c.seq, c.state_seq, c.t_us, c.num_joints, c.mode = k, k, t_us, 2, 0
        c.tau_nm = pad7(u_fn(t))
        ev.append(("ARM_COMMAND", c.encode()))
    st = rcs["controller_status_t"]()
    st.seq, st.t_us, st.state, st.state_name, st.fault_reason = 7, (n - 1) * 1000, 2, state, fault
    st.robot, st.controller, st.clock_mode, st.ticks, st.overruns = "arm2", kind, "lockstep", n, 3
    st.period_err_p50_us, st.period_err_p99_us, st.period_err_p999_us, st.period_err_max_us = 5, 20, 40, 80
    st.link_quality = 1.0
    ev.append(("CTRL_STATUS", st.encode()))
    sim = rcs["sim_status_t"]()
    sim.seq, sim.clock_mode, sim.steps, sim.commands_received, sim.done = 30, "lockstep", n, n, 1
    ev.append(("SIM_STATUS", sim.encode()))
    return ev


def e_ramp(k, t):
    return [1e-6 * k, 2e-6 * k]          # e identifies the tick it was taken at


def u_smooth(t):
    return [np.sin(2 * np.pi * 5 * t), 2 + 0.5 * t]


def cli(*args):
    return subprocess.run([sys.executable, str(TOOLS / "analyze_run.py"), *map(str, args)],
                          capture_output=True, text=True)


# ---------------------------------------------------------------- reader

def test_reader_round_trip_skips_self_test_and_reports_gaps(tmp_path):
    p = write_log(tmp_path / "a.lcmlog", [
        (0, 10, "LCM_SELF_TEST", b"lcm self test"),
        (1, 20, "A", b"\x01\x02"), (2, 30, "BB", b""), (5, 40, "A", b"x" * 300)])
    r = lcmlog.LogReader(p)
    evs = list(r)
    assert evs == [(1, 20, "A", b"\x01\x02"), (2, 30, "BB", b""), (5, 40, "A", b"x" * 300)]
    assert r.self_test_skipped == 1 and r.events_read == 3
    assert r.event_number_gaps == [(2, 5)]


def test_reader_errors(tmp_path):
    good = event_bytes(0, 1, "A", b"abcd") + event_bytes(1, 2, "A", b"efgh")
    with pytest.raises(lcmlog.LogError, match="no such log file"):
        list(lcmlog.LogReader(tmp_path / "missing.lcmlog"))
    (tmp_path / "empty").write_bytes(b"")
    with pytest.raises(lcmlog.LogError, match="empty log file"):
        list(lcmlog.LogReader(tmp_path / "empty"))

    bad = bytearray(good + event_bytes(2, 3, "A", b"ijkl"))
    bad[len(good)] ^= 0xFF                           # third event's sync word
    (tmp_path / "bad").write_bytes(bytes(bad))
    with pytest.raises(lcmlog.LogError, match="bad sync word") as ex:
        list(lcmlog.LogReader(tmp_path / "bad"))
    assert ex.value.offset == len(good) and ex.value.events_read == 2
    assert f"byte {len(good)}" in str(ex.value)

    (tmp_path / "absurd").write_bytes(good + struct.pack(">Iqqii", 0xEDA1DA01, 2, 3, 1, 1 << 30))
    with pytest.raises(lcmlog.LogError, match="absurd lengths"):
        list(lcmlog.LogReader(tmp_path / "absurd"))

    for cut in (5, 30):                              # inside the header / inside the data
        p = tmp_path / f"trunc{cut}"
        p.write_bytes(good + event_bytes(2, 3, "A", b"ijkl")[:cut])
        with pytest.raises(lcmlog.LogError, match="truncated last event.*2 events read") as ex:
            list(lcmlog.LogReader(p))
        assert ex.value.offset == len(good) and ex.value.events_read == 2
        with pytest.warns(lcmlog.LogTruncatedWarning):
            r = lcmlog.LogReader(p, strict=False)
            assert [e.data for e in r] == [b"abcd", b"efgh"]
        assert r.truncated and r.events_read == 2


def test_reader_gives_the_same_events_across_chunk_boundaries(tmp_path, monkeypatch):
    evs = [(k, 10 * k, "A" * (1 + k % 5), bytes(range(k % 7)) * (k % 11)) for k in range(60)]
    p = write_log(tmp_path / "a.lcmlog", evs)
    cut = tmp_path / "cut.lcmlog"
    cut.write_bytes(p.read_bytes()[:-3])
    for chunk in (1, 7, 33, 1 << 20):                # an event split anywhere, or all in one read
        monkeypatch.setattr(lcmlog, "CHUNK", chunk)
        assert [tuple(e) for e in lcmlog.LogReader(p)] == evs, chunk
        with pytest.warns(lcmlog.LogTruncatedWarning, match="event 59 cut after"):
            assert [tuple(e) for e in lcmlog.LogReader(cut, strict=False)] == evs[:-1], chunk


def random_message(cls, rng):
    """An instance of a generated class with random values of each field's
    type (its defaults say: int, float or a list of them; strings random)."""
    m = cls()
    for name in cls.__slots__:
        v = getattr(m, name)
        if isinstance(v, list):
            setattr(m, name, [float(rng.normal()) if isinstance(x, float) else int(rng.integers(-100, 100))
                              for x in v])
        elif isinstance(v, float):
            setattr(m, name, float(rng.normal()))
        elif isinstance(v, bool):
            setattr(m, name, bool(rng.integers(2)))
        elif isinstance(v, int):
            setattr(m, name, int(rng.integers(-100, 100)))
        elif isinstance(v, str):
            setattr(m, name, "x" * int(rng.integers(5)))
    return m


def test_fixed_decoders_agree_with_lcm_gen(gen_dir):
    """Every type of lcmtypes/ that lcmfixed lays out decodes as lcm-gen's
    decode does; the others (strings, variable arrays) are left to it."""
    by_name = ar.load_bindings(gen_dir)[1]
    rng = np.random.default_rng(3)
    fixed = []
    for lcm in sorted((REPO / "lcmtypes").glob("*.lcm")):
        for name, fields in lcmfixed.parse_lcm(lcm.read_text()).items():
            cls = by_name[name]
            dec = lcmfixed.fixed_decoder(cls, fields)
            assert (dec is None) == (fields is None), name
            if dec is None:
                continue
            fixed.append(name)
            for _ in range(20):
                data = random_message(cls, rng).encode()
                a, b = dec(data), cls.decode(data)
                assert type(a) is cls
                assert [getattr(a, f) for f in cls.__slots__] == [getattr(b, f) for f in cls.__slots__], name
            with pytest.raises(Exception):       # one byte short: lcm-gen's decode, which raises
                dec(data[:-1])
            assert dec(data + b"\0").seq == cls.decode(data + b"\0").seq
    assert {"arm_state_t", "arm_command_t", "arm_setpoint_t", "tendon_command_t"} <= set(fixed)
    assert "param_set_t" not in fixed                # strings: no fixed size
    # a layout that does not describe the class is refused
    fields = lcmfixed.parse_lcm((REPO / "lcmtypes" / "arm_state_t.lcm").read_text())["arm_state_t"]
    assert lcmfixed.fixed_decoder(by_name["arm_state_t"], fields[::-1]) is None
    short = [fields[0], fields[1], ("int8_t", "num_joints", None)] + fields[3:]
    assert lcmfixed.fixed_decoder(by_name["arm_state_t"], short) is None


def test_parse_lcm_subset():
    got = lcmfixed.parse_lcm("""package p; /* a */ struct a_t { int64_t seq; // c
        double q[3]; const int8_t X = 1; } struct b_t { int32_t n; double v[n]; }
        struct c_t { string s; } struct d_t { double m[2][2]; }""")
    assert got == {"a_t": [("int64_t", "seq", None), ("double", "q", 3)], "b_t": None, "c_t": None, "d_t": None}


LIBLCM_WRITER = r"""
#include <lcm/eventlog.h>
#include <string.h>
int main(int argc, char **argv) {
    lcm_eventlog_t *log = lcm_eventlog_create(argv[1], "w");
    if (!log) return 1;
    for (int i = 0; i < 3; i++) {
        char data[16]; memset(data, 'a' + i, sizeof data);
        lcm_eventlog_event_t ev = {.eventnum = 100, .timestamp = 1000 + i, .channellen = 9,
                                   .datalen = 10 + i, .channel = "ARM_STATE", .data = data};
        if (lcm_eventlog_write_event(log, &ev)) return 1;
    }
    lcm_eventlog_destroy(log);
    return 0;
}
"""


def test_reader_reads_liblcm_written_log(tmp_path):
    """Cross-check against liblcm's own writer (the one lcm-logger uses)."""
    if shutil.which("gcc") is None or not Path("/usr/include/lcm/eventlog.h").exists():
        pytest.skip("gcc or liblcm-dev missing")
    (tmp_path / "w.c").write_text(LIBLCM_WRITER)
    subprocess.run(["gcc", "-o", str(tmp_path / "w"), str(tmp_path / "w.c"), "-llcm"], check=True)
    subprocess.run([str(tmp_path / "w"), str(tmp_path / "c.lcmlog")], check=True)
    r = lcmlog.LogReader(tmp_path / "c.lcmlog")
    evs = list(r)
    assert [(e.timestamp_us, e.channel, e.data) for e in evs] == [
        (1000 + i, "ARM_STATE", bytes([ord("a") + i]) * (10 + i)) for i in range(3)]
    # liblcm numbers the events it writes itself, consecutively from 0.
    assert [e.event_number for e in evs] == [0, 1, 2] and r.event_number_gaps == []


LCM_PUBLISHER = r"""
#include <lcm/lcm.h>
#include <unistd.h>
int main(int argc, char **argv) {
    lcm_t *lcm = lcm_create(argv[1]);
    if (!lcm) return 1;
    for (int i = 0; i < 20; i++) {
        unsigned char data[100] = {(unsigned char)i};
        lcm_publish(lcm, "ARM_STATE", data, sizeof data);
        usleep(10000);
    }
    lcm_destroy(lcm);
    return 0;
}
"""


def test_reader_reads_lcm_logger_log(tmp_path):
    """End to end with the real lcm-logger, on a private multicast group."""
    if not (shutil.which("gcc") and shutil.which("lcm-logger") and Path("/usr/include/lcm/lcm.h").exists()):
        pytest.skip("gcc, lcm-logger or liblcm-dev missing")
    (tmp_path / "p.c").write_text(LCM_PUBLISHER)
    subprocess.run(["gcc", "-o", str(tmp_path / "p"), str(tmp_path / "p.c"), "-llcm"], check=True)
    url = "udpm://239.255.76.91:7691?ttl=0"
    log = tmp_path / "real.lcmlog"
    logger = subprocess.Popen(["lcm-logger", f"--lcm-url={url}", "-f", str(log)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        time.sleep(1.0)                                  # let it subscribe
        pub = subprocess.run([str(tmp_path / "p"), url], capture_output=True)
        time.sleep(0.3)
    finally:
        logger.send_signal(signal.SIGINT)
        logger.wait(timeout=10)
    if pub.returncode != 0 or not log.exists() or log.stat().st_size == 0:
        pytest.skip("UDP multicast not available here")
    r = lcmlog.LogReader(log)
    evs = list(r)
    assert evs and all(e.channel == "ARM_STATE" and len(e.data) == 100 for e in evs)
    sent = [e.data[0] for e in evs]                     # UDP may lose some, never reorder here
    assert sent == sorted(set(sent)) and set(sent) <= set(range(20))
    assert [e.event_number for e in evs] == list(range(len(evs))) and r.event_number_gaps == []
    assert all(b.timestamp_us > a.timestamp_us for a, b in zip(evs, evs[1:]))


# ---------------------------------------------------------------- metrics

T_WIN = np.arange(500, 3001) / FS          # the t >= 0.5 s window of a 3 s run


def test_hf_ratio_of_smooth_signal_is_zero():
    assert ar.hf_power_ratio(T_WIN, np.sin(2 * np.pi * 5 * T_WIN)) < 1e-4


def test_alternating_sign_is_all_high_frequency():
    u = np.where(np.arange(T_WIN.size) % 2 == 0, 1.0, -1.0)
    assert ar.hf_power_ratio(T_WIN, u) > 0.99
    assert ar.du_sign_changes_per_s(T_WIN, u) == pytest.approx(1000, rel=2e-3)


def test_250hz_square_wave():
    u = np.sign(np.sin(2 * np.pi * 250 * T_WIN + np.pi / 4))
    assert ar.hf_power_ratio(T_WIN, u) > 0.9
    # sampled at 1 kHz it is +,+,-,-: one du sign change every 2 ms
    assert ar.du_sign_changes_per_s(T_WIN, u) == pytest.approx(500, rel=2e-3)


def test_hf_ratio_analytic_share_with_trend():
    a_lo, a_hi = 1.0, 0.5          # 10 Hz and 100 Hz sines: share a_hi^2 / (a_lo^2 + a_hi^2)
    u = 3 + 40 * T_WIN + a_lo * np.sin(2 * np.pi * 10 * T_WIN) + a_hi * np.sin(2 * np.pi * 100 * T_WIN)
    assert ar.hf_power_ratio(T_WIN, u) == pytest.approx(a_hi ** 2 / (a_lo ** 2 + a_hi ** 2), abs=2e-3)
    # the trend alone is removed, so a 100 Hz ripple on a ramp is all high frequency
    assert ar.hf_power_ratio(T_WIN, 5 - 80 * T_WIN + 0.01 * np.sin(2 * np.pi * 100 * T_WIN)) > 0.99
    assert ar.hf_power_ratio(T_WIN, 2 + 3 * T_WIN) == 0.0


def test_du_sign_changes_ignore_held_values():
    u = np.array([0, 1, 1, 1, 0, 0, -1, -1, 0.0])     # du: + 0 0 - 0 - 0 +  -> 2 changes
    assert ar.du_sign_changes_per_s(np.arange(9) / FS, u) == pytest.approx(2 / 0.008)


def test_du_sign_changes_ignore_rounding_noise_on_a_held_command():
    rng = np.random.default_rng(3)
    held = 2.5 + rng.uniform(-1e-9, 1e-9, T_WIN.size)       # a held torque and its rounding noise
    assert ar.du_sign_changes_per_s(T_WIN, held) == 0.0
    # the same noise on a 5 Hz sine: its 2 extrema per period, 25 in 2.5 s, still count
    u = np.sin(2 * np.pi * 5 * T_WIN) + rng.uniform(-1e-9, 1e-9, T_WIN.size)
    assert ar.du_sign_changes_per_s(T_WIN, u) == pytest.approx(25 / 2.5, abs=0.5)
    # steps just above the floor are a command's: an alternating 2e-6 N m is chatter
    alt = 2e-6 * np.where(np.arange(T_WIN.size) % 2 == 0, 1.0, -1.0)
    assert ar.du_sign_changes_per_s(T_WIN, alt) == pytest.approx(1000, rel=2e-3)


# ---------------------------------------------------------------- analysis of a run

@pytest.fixture(scope="module")
def run_log(tmp_path_factory, rcs):
    p = tmp_path_factory.mktemp("runs") / "sat.lcmlog"
    # t = k ms + 0.3 ms, tick 2000 (t = 2.0003 s) lost: the nearest is 1999 (1.9993 s)
    return write_log(p, run_events(rcs, e_ramp, u_smooth, t_offset_us=300, drop={2000, 2500, 2501},
                                   sensed_offset=1.0))


def test_analyze_log_figures_and_facts(run_log, gen_dir):
    r = ar.analyze_log(run_log, gen_dir)
    assert r["q_source"] == "ARM_TRUTH"                    # sensed is off by 1 rad
    assert r["e_at_2s"] == pytest.approx([1999e-6, 3998e-6]) and r["t_e_at_2s"] == pytest.approx(1.9993)
    assert r["max_abs_e_after_0_5s"] == pytest.approx([3000e-6, 6000e-6])
    ks = np.array([k for k in range(3001) if k not in {2000, 2500, 2501}])
    assert r["rms_e"] == pytest.approx([1e-6 * np.sqrt(np.mean(ks ** 2.0)), 2e-6 * np.sqrt(np.mean(ks ** 2.0))])
    assert r["hf_power_ratio"][0] < 1e-3 and r["hf_power_ratio"][1] == 0.0
    assert r["du_sign_changes_per_s"][0] == pytest.approx(2 * 5, abs=1)   # two extrema per period
    assert r["max_abs_u"] == pytest.approx([1.0, 3.5], abs=1e-3)
    assert (r["robot"], r["controller"], r["K"], r["K_joints"], r["gain_mode"]) == \
        ("arm2", "smc_sat", 12.5, [12.5, 13.5], 1)
    assert r["params"]["alpha"] == 0.1 and r["plant"]["payload_mass_kg"] == 0.147
    assert r["num_states"] == 2998 and r["duration_s"] == pytest.approx(3.0)
    g = r["gaps"]["ARM_TRUTH"]
    assert g["missing"] == 3 and g["missing_ranges"] == [[2000, 2000], [2500, 2501]]
    assert r["gaps"]["ARM_STATE"]["missing"] == 3
    assert r["gaps"]["ARM_COMMAND"]["missing"] == 0 and r["gaps"]["ARM_SETPOINT"]["duplicates"] == 0
    assert r["final_state"] == "running" and r["fault_reason"] == ""
    assert r["timing"]["period_err_p99_us"] == 20 and r["timing"]["overruns"] == 3
    assert r["sim_status"]["steps"] == 3001 and r["sim_status"]["done"] == 1
    assert any("ARM_TRUTH: 3 missing" in w for w in r["warnings"])


def test_sensed_state_used_without_truth_and_short_run(tmp_path, rcs, gen_dir):
    p = write_log(tmp_path / "s.lcmlog", run_events(rcs, e_ramp, u_smooth, duration=1.5, truth=False))
    r = ar.analyze_log(p, gen_dir)
    assert r["q_source"] == "ARM_STATE"
    assert r["e_at_2s"] is None and r["t_e_at_2s"] is None       # the run ends at 1.5 s
    assert r["max_abs_e_after_0_5s"] == pytest.approx([1500e-6, 3000e-6])


def test_chattering_command_detected(tmp_path, rcs, gen_dir):
    chatter = lambda t: [1.0 if round(t * FS) % 2 else -1.0, np.sign(np.sin(2 * np.pi * 250 * t + 0.7))]  # noqa: E731
    p = write_log(tmp_path / "sgn.lcmlog", run_events(rcs, e_ramp, chatter, kind="smc_sgn"))
    r = ar.analyze_log(p, gen_dir)
    assert min(r["hf_power_ratio"]) > 0.9
    assert r["du_sign_changes_per_s"] == pytest.approx([1000, 500], rel=3e-3)


def test_transient_is_outside_the_window(tmp_path, rcs, gen_dir):
    """Big errors and chattering before t = 0.5 s count in rms_e and max_abs_u only."""
    e_fn = lambda k, t: [0.1, -0.2] if t < 0.5 else e_ramp(k, t)  # noqa: E731
    u_fn = lambda t: [(-1) ** round(t * FS) * 9.0] * 2 if t < 0.5 else u_smooth(t)  # noqa: E731
    r = ar.analyze_log(write_log(tmp_path / "tr.lcmlog", run_events(rcs, e_fn, u_fn)), gen_dir)
    assert r["max_abs_e_after_0_5s"] == pytest.approx([3000e-6, 6000e-6])
    assert r["rms_e"][0] > 0.1 * np.sqrt(500 / 3001) and r["max_abs_u"] == [9.0, 9.0]
    assert r["hf_power_ratio"][0] < 1e-3 and r["du_sign_changes_per_s"][0] == pytest.approx(10, abs=1)


def test_summarize_arm2():
    def run(kind, mode, K):
        return {"log": f"{kind}{mode}", "robot": "arm2", "controller": kind, "gain_mode": mode, "K": K,
                **{f: [K, -K] for f in ar.FIGURES}}
    runs = [run("smc_sgn", 1, 10), run("smc_sat", 1, 11), run("smc_pi_sat", 1, 12), run("smc_sgn", 0, 99),
            run("smc_pi_sat", 2, 5), run("pd", 1, 1)]
    s = ar.summarize_arm2(runs)
    assert set(s) == {"sgn", "sat", "pi_sat", "paper_gain"} and set(s["paper_gain"]) == {"sgn"}
    assert s["sat"]["K"] == 11 and s["sat"]["rms_e"] == [11, -11] and s["paper_gain"]["sgn"]["K"] == 99
    assert set(s["pi_sat"]) == set(ar.FIGURES) | {"K", "log"}
    with pytest.raises(ValueError, match="two smc_sat runs"):
        ar.summarize_arm2(runs + [run("smc_sat", 1, 13)])


# ---------------------------------------------------------------- CLI

def test_cli_table_json_plots(run_log, gen_dir, tmp_path, rcs):
    other = write_log(tmp_path / "pi.lcmlog", run_events(rcs, e_ramp, u_smooth, kind="smc_pi_sat", K=7,
                                                         gain_mode=0, state="fault", fault="tau limit"))
    out = cli(run_log, other, "--gen", gen_dir, "--json", tmp_path / "r.json", "--plots", tmp_path / "plots",
              "--summary", tmp_path / "summary.json")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0].split()[:3] == ["log", "controller", "K"]
    assert lines[1].split()[:5] == ["sat.lcmlog", "smc_sat", "12.5", "2.00e-03", "4.00e-03"]
    assert "fault (tau limit)" in out.stdout
    runs = json.loads((tmp_path / "r.json").read_text())["runs"]
    assert [r["controller"] for r in runs] == ["smc_sat", "smc_pi_sat"]
    assert runs[0]["e_at_2s"] == pytest.approx([1999e-6, 3998e-6]) and "series" not in runs[0]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["sat"]["K"] == 12.5 and summary["paper_gain"]["pi_sat"]["K"] == 7
    assert sorted(p.name for p in (tmp_path / "plots").iterdir()) == ["compare_errors.png", "pi.png", "sat.png"]
    assert (tmp_path / "plots" / "sat.png").read_bytes()[:4] == b"\x89PNG"


def assert_clean_failure(out, pattern):
    assert out.returncode == 2, (out.stdout, out.stderr)
    assert "Traceback" not in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1, out.stderr
    assert pattern in out.stderr, out.stderr


def test_cli_bad_logs(tmp_path, rcs, gen_dir):
    events = run_events(rcs, e_ramp, u_smooth, duration=0.2)
    data = b"".join(event_bytes(i, 1000 * i, ch, d) for i, (ch, d) in enumerate(events))
    (tmp_path / "trunc.lcmlog").write_bytes(data[:-7])
    assert_clean_failure(cli(tmp_path / "trunc.lcmlog", "--gen", gen_dir), "truncated last event")
    ok = cli(tmp_path / "trunc.lcmlog", "--gen", gen_dir, "--allow-truncated")
    assert ok.returncode == 0 and "truncated log" in ok.stderr

    corrupt = bytearray(data)
    corrupt[len(event_bytes(0, 0, *events[0]))] = 0x00
    (tmp_path / "corrupt.lcmlog").write_bytes(bytes(corrupt))
    assert_clean_failure(cli(tmp_path / "corrupt.lcmlog", "--gen", gen_dir), "bad sync word")

    (tmp_path / "empty.lcmlog").write_bytes(b"")
    assert_clean_failure(cli(tmp_path / "empty.lcmlog", "--gen", gen_dir), "empty log file")
    assert_clean_failure(cli(tmp_path / "missing.lcmlog", "--gen", gen_dir), "no such log file")
    assert_clean_failure(cli(tmp_path / "corrupt.lcmlog", "--gen", tmp_path / "nogen"), "lcm-gen -p --ppath")

    no_state = [ev for ev in events if ev[0] not in ("ARM_STATE", "ARM_TRUTH")]
    write_log(tmp_path / "nostate.lcmlog", no_state)
    assert_clean_failure(cli(tmp_path / "nostate.lcmlog", "--gen", gen_dir), "no decodable state messages")


def test_cli_wrong_fingerprint(tmp_path, rcs, gen_dir):
    events = run_events(rcs, e_ramp, u_smooth, duration=0.2, truth=False)
    cmd_fp = rcs["arm_command_t"]._get_packed_fingerprint()
    # every state with a wrong fingerprint: nothing to analyse
    bad_states = [(ch, cmd_fp + d[8:] if ch == "ARM_STATE" else d) for ch, d in events]
    write_log(tmp_path / "fp.lcmlog", bad_states)
    out = cli(tmp_path / "fp.lcmlog", "--gen", gen_dir)
    assert_clean_failure(out, "ARM_STATE: 201 with wrong fingerprint")
    assert "rcs.arm_command_t; expected rcs.arm_state_t" in out.stderr
    # one stray command with an unknown fingerprint: counted, the run is still analysed
    i = next(i for i, ev in enumerate(events) if ev[0] == "ARM_COMMAND")
    events[i] = ("ARM_COMMAND", b"\x00" * 8 + events[i][1][8:])
    write_log(tmp_path / "fp1.lcmlog", events)
    out = cli(tmp_path / "fp1.lcmlog", "--gen", gen_dir, "--json", tmp_path / "fp1.json")
    assert out.returncode == 0 and "ARM_COMMAND: 1 with wrong fingerprint" in out.stderr
    run = json.loads((tmp_path / "fp1.json").read_text())["runs"][0]
    assert run["log_info"]["decode_errors"]["ARM_COMMAND"]["wrong_fingerprint"] == 1
    assert run["gaps"]["ARM_COMMAND"]["unanswered_before"] == 1


def test_cli_help():
    out = cli("--help")
    assert out.returncode == 0 and "--gen" in out.stdout and "--plots" in out.stdout
