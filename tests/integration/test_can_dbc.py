"""Frames made by the firmware's C codec (firmware/core/fw_can.c)
decode with cantools and firmware/can/rcs.dbc to the values encoded, to the
DBC's resolution; and frames cantools encodes from the DBC decode in the C
codec. cantools is test-only, in the venv build/venv (created and filled
here if needed; no network means a failure, not a skip)."""
import json
import random
import subprocess
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DBC = ROOT / "firmware/can/rcs.dbc"
VENV = ROOT / "build/venv"

HARNESS = r"""
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fw_can.h"

static void put_frame(const fw_can_frame *f) {
    printf("%x %d %d ", (unsigned)f->id, f->len, f->fd);
    for (int i = 0; i < f->len; ++i) printf("%02x", f->data[i]);
    printf("\n");
}

int main(void) {
    char op[16];
    int robot, variant, n;
    while (scanf("%15s %d %d %d", op, &robot, &variant, &n) == 4) {
        fw_can_cfg c = {(fw_can_robot)robot, (fw_can_variant)variant, n, robot == 2 ? 2 : 0, 1e-3};
        fw_can_frame f[FW_CAN_MAX_FRAMES];
        int nf = 0, rc = 0;
        if (!strcmp(op, "state")) {
            fw_state s; memset(&s, 0, sizeof s);
            long long seq; if (scanf("%lld", &seq) != 1) return 2;
            s.seq = seq; s.n = n;
            for (int j = 0; j < n; ++j) if (scanf("%lf %lf", &s.q_rad[j], &s.qd_rad_s[j]) != 2) return 2;
            rc = fw_can_encode_state(&c, &s, f, FW_CAN_MAX_FRAMES, &nf);
        } else if (!strcmp(op, "cmd")) {
            fw_command m; memset(&m, 0, sizeof m);
            unsigned counter; long long seq; int mode, nv;
            if (scanf("%u %lld %d %d", &counter, &seq, &mode, &nv) != 4) return 2;
            m.state_seq = seq; m.mode = (fw_command_mode)mode;
            double *v = robot == 2 ? m.tension_n : m.tau_nm;
            if (robot == 2) m.num_tendons = nv; else m.n = nv;
            for (int j = 0; j < nv; ++j) if (scanf("%lf", &v[j]) != 1) return 2;
            rc = fw_can_encode_command(&c, &m, counter, f, FW_CAN_MAX_FRAMES, &nf);
        } else if (!strcmp(op, "dstate")) {
            /* frames: count, then id len fd hex each; prints rc and the state */
            fw_can_rx rx; fw_state out; memset(&out, 0, sizeof out);
            if (fw_can_rx_init(&rx, &c)) return 3;
            int k; if (scanf("%d", &k) != 1) return 2;
            for (int i = 0; i < k; ++i) {
                fw_can_frame g; memset(&g, 0, sizeof g);
                unsigned id; int len, fd; char hex[160];
                if (scanf("%x %d %d %159s", &id, &len, &fd, hex) != 4) return 2;
                g.id = id; g.len = (uint8_t)len; g.fd = (uint8_t)fd;
                for (int b = 0; b < len; ++b) { unsigned x; sscanf(hex + 2 * b, "%2x", &x); g.data[b] = (uint8_t)x; }
                rc = fw_can_rx_state(&rx, &g, &out);
            }
            printf("%d %lld", rc, (long long)out.seq);
            for (int j = 0; j < out.n; ++j) printf(" %.10f %.10f", out.q_rad[j], out.qd_rad_s[j]);
            printf("\n");
            continue;
        } else return 2;
        printf("%d %d\n", rc, nf);
        for (int i = 0; i < nf; ++i) put_frame(&f[i]);
    }
    return 0;
}
"""

DECODER = textwrap.dedent("""
    import json, sys, cantools
    db = cantools.database.load_file(sys.argv[1])
    req = json.load(sys.stdin)
    out = {"decoded": [], "encoded": []}
    for fid, data in req["decode"]:
        m = db.get_message_by_frame_id(fid)
        out["decoded"].append([m.name, m.length, m.is_fd, m.decode(bytes.fromhex(data), decode_choices=False, scaling=True)])
    for name, sigs in req["encode"]:
        m = db.get_message_by_name(name)
        out["encoded"].append([m.frame_id, m.length, m.encode(sigs, strict=True).hex()])
    out["picked"] = []
    for fid, values in req.get("encode_picked", []):   # the message's signals out of all the values
        m = db.get_message_by_frame_id(fid)
        out["picked"].append(m.encode({s.name: values[s.name] for s in m.signals}, strict=True).hex())
    json.dump(out, sys.stdout)
""")

ROBOTS = {"ARM2": (0, [2]), "PUMA560": (1, [6]), "XJOINT": (2, [2, 3, 4, 5, 6])}
Q_RES, QD_RES, TAU_RES, TEN_RES = 1e-5, 1e-4, 1e-2, 1e-2


def venv_python():
    py = VENV / "bin/python"
    if not py.exists():
        r = subprocess.run(["/usr/bin/python3", "-m", "venv", str(VENV)], capture_output=True, text=True)
        assert r.returncode == 0, f"cannot create {VENV}: {r.stderr}"
    if subprocess.run([str(py), "-c", "import cantools"], capture_output=True).returncode != 0:
        r = subprocess.run([str(py), "-m", "pip", "install", "-q", "cantools==45.1.0"], capture_output=True, text=True,
                           timeout=600)
        if r.returncode != 0:
            pytest.fail(f"cantools (test-only, PyPI) could not be installed into {VENV}: {r.stderr[-2000:]}")
    return py


@pytest.fixture(scope="module")
def harness(tmp_path_factory):
    d = tmp_path_factory.mktemp("can")
    (d / "h.c").write_text(HARNESS)
    exe = d / "can_harness"
    subprocess.run(["gcc", "-std=c11", "-O2", "-Wall", "-Wextra", "-Werror", "-I", str(ROOT / "firmware/core"),
                    str(d / "h.c"), str(ROOT / "firmware/core/fw_can.c"), str(ROOT / "firmware/core/fw_busload.c"),
                    "-lm", "-o", str(exe)], check=True)
    return exe


@pytest.fixture(scope="module")
def cantools_py():
    return venv_python()


def run_harness(exe, lines):
    r = subprocess.run([str(exe)], input="\n".join(lines) + "\n", capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    return r.stdout.splitlines()


def parse_encoded(out):
    """Blocks of `rc nf` then nf frame lines."""
    blocks, i = [], 0
    while i < len(out):
        rc, nf = map(int, out[i].split())
        frames = [(int(a, 16), int(b), int(c), h) for a, b, c, h in (l.split() for l in out[i + 1:i + 1 + nf])]
        blocks.append((rc, frames))
        i += 1 + nf
    return blocks


def cantools_run(py, decode=(), encode=(), encode_picked=()):
    r = subprocess.run([str(py), "-c", DECODER, str(DBC)], input=json.dumps({"decode": list(decode),
                       "encode": list(encode), "encode_picked": list(encode_picked)}), capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def cases():
    for robot, (code, ns) in ROBOTS.items():
        for n in ns:
            for variant in (0, 1):
                yield robot, code, n, variant


def test_states_and_commands_from_the_c_codec_decode_with_cantools(harness, cantools_py):
    rng = random.Random(5)
    lines, expect = [], []
    for robot, code, n, variant in cases():
        for k in range(5):
            seq = rng.randrange(0, 10**6)
            q = [rng.uniform(-83.8, 83.8) for _ in range(n)]
            qd = [rng.uniform(-52.4, 52.4) for _ in range(n)]
            if k == 0:   # the ends of the ranges and the sign
                q[0], qd[0] = 83.88607, -52.4287
            lines.append(f"state {code} {variant} {n} {seq} " + " ".join(f"{a!r} {b!r}" for a, b in zip(q, qd)))
            expect.append(("state", robot, n, variant, seq, q, qd))
            nv = 2 if robot == "XJOINT" else n
            vals = [rng.uniform(0, 655.3) if robot == "XJOINT" else rng.uniform(-327.6, 327.6) for _ in range(nv)]
            counter, mode = rng.randrange(16), rng.randrange(2)
            lines.append(f"cmd {code} {variant} {n} {counter} {seq} {mode} {nv} " + " ".join(repr(v) for v in vals))
            expect.append(("cmd", robot, n, variant, seq, (counter, mode), vals))
    blocks = parse_encoded(run_harness(harness, lines))
    assert len(blocks) == len(expect)
    frames = [f for _, fr in blocks for f in fr]
    dec = cantools_run(cantools_py, decode=[(fid, h) for fid, _, _, h in frames])["decoded"]
    assert len(dec) == len(frames)
    it = iter(zip(frames, dec))
    checked = 0
    for (rc, fr), (kind, robot, n, variant, seq, a, b) in zip(blocks, expect):
        assert rc == 0, (kind, robot, n, variant)
        got = [next(it) for _ in fr]
        for (fid, ln, fd, _), (name, dlen, is_fd, sig) in got:
            assert name.startswith(robot + "_"), (hex(fid), name)
            assert ln == dlen and bool(fd) == bool(is_fd) == (variant == 1), (name, ln, dlen, fd, is_fd)
        if kind == "state":
            q, qd = a, b
            assert len(got) == (1 if variant else n)
            for _, (name, _, _, sig) in got:
                assert sig["COUNTER"] == seq % counter_mod(variant)
            if variant:
                sig = got[0][1][3]
                pairs = [(sig[f"Q_{j + 1}"], sig[f"QD_{j + 1}"]) for j in range(n)]
                assert got[0][1][0] == f"{robot}_STATE_FD_{n}J"
            else:
                pairs = [(s["Q"], s["QD"]) for _, (_, _, _, s) in got]
                assert [g[1][0] for g in got] == [f"{robot}_STATE_{j + 1}" for j in range(n)]
            for j, (gq, gqd) in enumerate(pairs):
                assert abs(gq - q[j]) <= Q_RES / 2 + 1e-9, (robot, variant, j, gq, q[j])
                assert abs(gqd - qd[j]) <= QD_RES / 2 + 1e-9, (robot, variant, j, gqd, qd[j])
                checked += 1
        else:
            (counter, mode), vals = a, b
            key, res = ("TENSION", TEN_RES) if robot == "XJOINT" else ("TAU", TAU_RES)
            got_vals = {}
            for _, (name, _, _, sig) in got:
                assert sig["COUNTER"] == counter and sig["STATE_ECHO"] == seq % 16 and sig["MODE"] == mode, sig
                got_vals.update({k: v for k, v in sig.items() if k.startswith(key)})
            assert len(got_vals) == len(vals)
            for i, v in enumerate(vals):
                assert abs(got_vals[f"{key}_{i + 1}"] - v) <= res / 2 + 1e-9, (robot, variant, i)
                checked += 1
    assert checked > 200


def counter_mod(variant):
    """A state frame's COUNTER is the seq mod 16 (classic) or mod 65536 (STATE_FD: 16 bits)."""
    return 65536 if variant else 16


def test_c_codec_decodes_states_that_cantools_encodes(harness, cantools_py):
    rng = random.Random(7)
    enc, plan = [], []
    for robot, code, n, variant in cases():
        seq = rng.randrange(16, 10**6)
        q = [round(rng.uniform(-80, 80), 5) for _ in range(n)]
        qd = [round(rng.uniform(-50, 50), 4) for _ in range(n)]
        if variant:
            sigs = {"COUNTER": seq % counter_mod(variant)}
            for j in range(n):
                sigs[f"Q_{j + 1}"], sigs[f"QD_{j + 1}"] = q[j], qd[j]
            enc.append((f"{robot}_STATE_FD_{n}J", sigs))
            k = 1
        else:
            enc += [(f"{robot}_STATE_{j + 1}", {"COUNTER": seq % 16, "Q": q[j], "QD": qd[j]}) for j in range(n)]
            k = n
        plan.append((code, n, variant, k, seq, q, qd))
    frames = iter(cantools_run(cantools_py, encode=enc)["encoded"])
    lines = []
    for code, n, variant, k, seq, q, qd in plan:
        fr = [next(frames) for _ in range(k)]
        lines.append(f"dstate {code} {variant} {n} {k} " + " ".join(f"{fid:x} {ln} {variant} {h}" for fid, ln, h in fr))
    out = run_harness(harness, lines)
    assert len(out) == len(plan)
    for line, (code, n, variant, k, seq, q, qd) in zip(out, plan):
        v = line.split()
        assert int(v[0]) == 1, (code, n, variant, line)   # FW_CAN_READY
        assert int(v[1]) == seq % counter_mod(variant)     # the first set gives its counter
        got = list(map(float, v[2:]))
        for j in range(n):
            assert abs(got[2 * j] - q[j]) <= Q_RES / 2, (code, n, variant, j)
            assert abs(got[2 * j + 1] - qd[j]) <= QD_RES / 2, (code, n, variant, j)


def test_dbc_frame_lengths_are_can_lengths_and_ids_are_11_bit(cantools_py):
    script = ("import cantools,sys,json; db=cantools.database.load_file(sys.argv[1]); "
              "print(json.dumps([[m.frame_id, m.length, m.is_fd, m.is_extended_frame] for m in db.messages]))")
    r = subprocess.run([str(cantools_py), "-c", script, str(DBC)], capture_output=True, text=True, check=True)
    msgs = json.loads(r.stdout)
    assert len(msgs) == 28
    for fid, ln, fd, ext in msgs:
        assert fid < 0x800 and not ext
        assert ln <= 8 if not fd else ln in (12, 16, 20, 24, 32, 48, 64) or ln <= 8


def test_c_codec_frames_are_the_cantools_encoding_byte_for_byte(harness, cantools_py):
    """The same values encoded by cantools give the same bytes (random values:
    no rounding ties, where Python's round goes to even and C's away from 0)."""
    rng = random.Random(9)
    lines, plan = [], []
    for robot, code, n, variant in cases():
        for _ in range(10):
            seq = rng.randrange(0, 10**6)
            values = {"COUNTER": seq % counter_mod(variant)}
            q = [rng.uniform(-83.8, 83.8) for _ in range(n)]
            qd = [rng.uniform(-52.4, 52.4) for _ in range(n)]
            for j in range(n):
                values[f"Q_{j + 1}"], values[f"QD_{j + 1}"] = q[j], qd[j]
            lines.append(f"state {code} {variant} {n} {seq} " + " ".join(f"{a!r} {b!r}" for a, b in zip(q, qd)))
            plan.append(("state", values))
            nv = 2 if robot == "XJOINT" else n
            key = "TENSION" if robot == "XJOINT" else "TAU"
            vals = [rng.uniform(0, 655.3) if robot == "XJOINT" else rng.uniform(-327.6, 327.6) for _ in range(nv)]
            counter, mode = rng.randrange(16), rng.randrange(2)
            lines.append(f"cmd {code} {variant} {n} {counter} {seq} {mode} {nv} " + " ".join(repr(v) for v in vals))
            plan.append(("cmd", {"COUNTER": counter, "STATE_ECHO": seq % 16, "MODE": mode,
                                 **{f"{key}_{i + 1}": v for i, v in enumerate(vals)}}))
    blocks = parse_encoded(run_harness(harness, lines))
    assert len(blocks) == len(plan)
    picked, ours = [], []
    for (rc, frames), (kind, values) in zip(blocks, plan):
        assert rc == 0
        for fid, ln, _, hexdata in frames:
            v = dict(values)
            if kind == "state" and len(frames) > 1:   # classic: one joint per frame, its ID names it
                j = (fid & 0xFF) - 0x20 + 1
                v["Q"], v["QD"] = values[f"Q_{j}"], values[f"QD_{j}"]
            picked.append((fid, v))
            ours.append(hexdata)
    theirs = cantools_run(cantools_py, encode_picked=picked)["picked"]
    assert len(theirs) == len(ours) == 500   # 10 ticks of the 14 layouts: 500 frames
    for (fid, _), a, b in zip(picked, ours, theirs):
        assert a == b, (hex(fid), a, b)
