"""rcs-campaign (host/tools/rcs_campaign.py, build/bin/rcs-campaign): a spec's
grid and random draws expanded into cases (against numpy's linspace/geomspace
and the draws regenerated from each row's seed), a malformed spec refused with
a one-line error and exit 2, and, with a fake runner (a tiny command that
succeeds, fails, hangs or sleeps on demand, no closed loop), a failing and a
hung case recorded, and a campaign killed mid-way resumed with only the missing
cases. End to end: the arm2_smoke spec (4 arm2 cases of 0.3 s) on a
LocalCluster of 2 workers, a row reproduced by rcs-run alone, and the same
spec on a `dask scheduler` + `dask worker` started here giving the same table."""
import csv
import json
import math
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("RCS_BUILD", ROOT / "build")).resolve()
EXE = BUILD / "bin/rcs-campaign"
VENV_BIN = BUILD / "venv/bin"

# A stand-in for rcs-run: `fake.py CALLS SCENARIO --set K=V .. --out DIR ..`.
# firmware.fake = ok | fail | hang, firmware.sleep_s = S; it appends the case
# folder's name to CALLS and writes summary.json with m = 2 * plant.payload_mass
# and the transport it was given; its --help offers a batch transport.
FAKE = r'''
import json, os, sys, time
from pathlib import Path
if "--help" in sys.argv:
    print("  --transport lcm|can|batch    state and commands over LCM, SocketCAN or in one process")
    sys.exit(0)
calls, args = sys.argv[1], sys.argv[2:]
sets = dict(a.split("=", 1) for a in (args[i + 1] for i, x in enumerate(args) if x == "--set"))
out = Path(args[args.index("--out") + 1])
with open(calls, "a") as f:
    f.write(out.name + "\n")
(out / "pid").write_text(str(os.getpid()))
time.sleep(float(sets.get("firmware.sleep_s", 0)))
mode = sets.get("firmware.fake", '"ok"').strip('"')
if mode == "fail":
    print("fake: the plant went unstable at t = 0.1 s", file=sys.stderr)
    sys.exit(4)
if mode == "hang":
    time.sleep(600)
m = 2 * float(sets.get("plant.payload_mass", 0))
transport = args[args.index("--transport") + 1]
(out / "summary.json").write_text(json.dumps({"analysis": {"m": m, "v": [1.5, 2.5], "given_transport": transport}}))
'''


def campaign(*args, timeout=300):
    if not EXE.exists():
        pytest.fail(f"{EXE} is missing: run `make all` first")
    if not (VENV_BIN / "python").exists():
        pytest.fail(f"{VENV_BIN / 'python'} is missing: run `make py` first")
    return subprocess.run([str(EXE), *map(str, args)], capture_output=True, text=True, timeout=timeout)


def write_spec(tmp_path, text, name="spec.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def listed(spec):
    r = campaign(spec, "--list")
    assert r.returncode == 0, r.stderr
    return [json.loads(line) for line in r.stdout.splitlines()]


def read_csv(path):
    with open(path) as f:
        return {row["id"]: row for row in csv.DictReader(f)}


@pytest.fixture
def fake(tmp_path):
    script = tmp_path / "fake.py"
    script.write_text(FAKE)
    calls = tmp_path / "calls.txt"
    return f"/usr/bin/python3 {script} {calls}", calls


# ---------------------------------------------------------------- expansion and seeds

def test_grid_expansion(tmp_path):
    spec = write_spec(tmp_path, '''
scenario = "arm2_pi_sat"
metrics = ["rms_e"]
[set]
duration_s = 0.3
[grid]
"firmware.gain" = ["feasible", "paper"]
"firmware.alpha" = { linspace = [0.05, 0.2, 4] }
"firmware.phi" = { logspace = [0.05, 1, 3], size = 2 }
''')
    cases = listed(spec)
    assert len(cases) == 2 * 4 * 3
    lin, geo = np.linspace(0.05, 0.2, 4), np.geomspace(0.05, 1, 3)
    for i, c in enumerate(cases):    # the first key varies slowest
        g, a, p = i // 12, (i // 3) % 4, i % 3
        o = c["overrides"]
        assert o["duration_s"] == 0.3 and o["firmware.gain"] == ["feasible", "paper"][g]
        assert o["firmware.alpha"] == pytest.approx(lin[a], rel=1e-15)
        assert o["firmware.phi"] == pytest.approx([geo[p], geo[p]], rel=1e-14)
        assert c["index"] == i and c["scenario"] == "arm2_pi_sat"
    assert len({c["id"] for c in cases}) == len(cases)
    assert [c["id"] for c in listed(spec)] == [c["id"] for c in cases]   # stable


def test_random_draws_and_seeds(tmp_path):
    text = '''
scenario = "puma560_pi_sat"
metrics = ["rms_e"]
seed_key = "plant.seed"
[random]
n = 200
seed = {seed}
"plant.payload_mass" = {{ uniform = [0, 2.5] }}
"plant.tau_noise_nm" = {{ loguniform = [0.7, 1.3], size = 6 }}
"plant.q_noise_rad" = {{ normal = [0, 1e-4] }}
'''
    a = listed(write_spec(tmp_path, text.format(seed=3), "a.toml"))
    again = listed(write_spec(tmp_path, text.format(seed=3), "b.toml"))
    other = listed(write_spec(tmp_path, text.format(seed=4), "c.toml"))
    assert a == again                                         # same spec and seed: same cases
    assert len(a) == 200 and len({c["seed"] for c in a}) == 200
    assert all(x["overrides"] != y["overrides"] for x, y in zip(a, other))
    mass = np.array([c["overrides"]["plant.payload_mass"] for c in a])
    scale = np.array([c["overrides"]["plant.tau_noise_nm"] for c in a])
    noise = np.array([c["overrides"]["plant.q_noise_rad"] for c in a])
    assert mass.min() >= 0 and mass.max() <= 2.5 and abs(mass.mean() - 1.25) < 4 * 2.5 / math.sqrt(12 * 200)
    assert scale.shape == (200, 6) and scale.min() >= 0.7 and scale.max() <= 1.3
    spread = math.log(1.3) - math.log(0.7)
    assert abs(np.log(scale).mean() - math.log(0.7 * 1.3) / 2) < 4 * spread / math.sqrt(12 * 1200)
    assert len(np.unique(scale)) == scale.size                # per joint, independent
    assert abs(noise.mean()) < 4e-4 / math.sqrt(200) and 0.8e-4 < noise.std() < 1.2e-4
    for c in a[:20]:                                          # every draw regenerated from the row's seed
        assert c["overrides"]["plant.seed"] == c["seed"]
        rng = np.random.default_rng(c["seed"])
        assert c["overrides"]["plant.payload_mass"] == rng.uniform(0, 2.5, 1)[0]
        # exp may differ in the last bit between numpy builds (the row keeps the value itself)
        assert c["overrides"]["plant.tau_noise_nm"] == \
            pytest.approx(list(np.exp(rng.uniform(math.log(0.7), math.log(1.3), 6))), rel=4e-16)
        assert c["overrides"]["plant.q_noise_rad"] == rng.normal(0, 1e-4, 1)[0]


# ---------------------------------------------------------------- bad input

HEAD = 'scenario = "arm2_pi_sat"\nmetrics = ["rms_e"]\n'
MALFORMED = [
    (HEAD + 'repeats = 3\n[grid]\n"firmware.K" = [1]\n', "repeats: unknown key"),
    ('scenario = "no_such_scenario"\nmetrics = ["rms_e"]\n[grid]\n"firmware.K" = [1]\n', "scenario: no scenario"),
    ('metrics = ["rms_e"]\n[grid]\n"firmware.K" = [1]\n', "scenario: missing"),
    (HEAD + '[grid]\n"firmware.K" = { logspace = [0, 10, 5] }\n',
     "grid.firmware.K: logspace: lo and hi must be > 0"),
    (HEAD + '[grid]\n"firmware.K" = { linspace = [1, 10, 0] }\n',
     "grid.firmware.K: linspace: expected [lo, hi, n]"),
    (HEAD + '[random]\nn = 3\nseed = 1\n"plant.payload_mass" = { uniform = [2, 1] }\n',
     "random.plant.payload_mass: uniform: expected a <= b"),
    (HEAD + '[random]\nn = 3\n"plant.payload_mass" = { uniform = [0, 1] }\n',
     "random.seed: expected an integer"),
    (HEAD + '[grid]\n"gains.K" = [1, 2]\n', "unknown section gains"),
    (HEAD + 'timeout_s = -1\n[grid]\n"firmware.K" = [1]\n', "timeout_s: expected"),
    (HEAD + '[grid\n', "spec.toml"),
    (HEAD + 'plot = { z = "K" }\n[grid]\n"firmware.K" = [1]\n', "plot.z: expected"),
]


@pytest.mark.parametrize("text,needle", MALFORMED, ids=[n.split(":")[0] for _, n in MALFORMED])
def test_malformed_spec_refused(tmp_path, text, needle):
    r = campaign(write_spec(tmp_path, text), "--out", tmp_path / "out")
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rcs-campaign: ") and needle in lines[0], r.stderr
    assert not (tmp_path / "out").exists()                   # nothing started


def test_bad_options_refused(tmp_path):
    for args, needle in ((["arm2_smoke", "--workers", "0"], "--workers"), (["arm2_smoke", "--bogus"], "--bogus"),
                         (["no_such_spec"], "no such campaign spec"),
                         (["arm2_smoke", "--transport", "batch", "--runner", "/usr/bin/true"], "transport")):
        r = campaign(*args)
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and needle in r.stderr, (args, r.stderr)


# ---------------------------------------------------------------- failures, timeouts, resume

def test_failed_and_hung_cases_recorded(tmp_path, fake):
    runner, calls = fake
    spec = write_spec(tmp_path, '''
scenario = "arm2_pi_sat"
metrics = ["m", "v", "given_transport"]
timeout_s = 3
[grid]
"firmware.fake" = ["ok", "fail", "hang"]
"plant.payload_mass" = [0.25]
''')
    out = tmp_path / "out"
    r = campaign(spec, "--out", out, "--workers", 2, "--runner", runner, "--no-plot")
    assert r.returncode == 0, r.stderr
    rows = {json.loads(row["overrides"])["firmware.fake"]: row for row in read_csv(out / "campaign.csv").values()}
    assert set(rows) == {"ok", "fail", "hang"}
    assert rows["ok"]["status"] == "ok" and float(rows["ok"]["m"]) == 0.5 and float(rows["ok"]["v.1"]) == 2.5
    assert rows["ok"]["given_transport"] == "batch"           # the default where the runner offers it
    assert all(row["transport"] == "batch" and row["scenario_file"].endswith("arm2_pi_sat.toml")
               for row in rows.values())
    assert rows["fail"]["status"] == "failed" and rows["fail"]["rc"] == "4"
    assert rows["fail"]["error"] == "fake: the plant went unstable at t = 0.1 s"
    assert rows["hang"]["status"] == "timeout" and "timeout of 3 s" in rows["hang"]["error"]
    assert 3 <= float(rows["hang"]["wall_s"]) < 20
    pid = int((out / "cases" / rows["hang"]["id"] / "pid").read_text())
    assert not Path(f"/proc/{pid}").exists() or "Z" in Path(f"/proc/{pid}/stat").read_text().split()[2]
    assert "1 failed" in r.stderr and "1 timeout" in r.stderr


def test_resume_after_kill(tmp_path, fake):
    runner, calls = fake
    spec = write_spec(tmp_path, '''
scenario = "arm2_pi_sat"
metrics = ["m"]
[grid]
"plant.payload_mass" = { linspace = [0, 1, 6] }
"firmware.sleep_s" = [0.7]
''')
    out = tmp_path / "out"
    cmd = [str(EXE), str(spec), "--out", str(out), "--workers", "1", "--runner", runner, "--no-plot"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    journal = out / "cases.jsonl"
    t_end = time.monotonic() + 120
    while time.monotonic() < t_end and p.poll() is None and \
            (not journal.exists() or len(journal.read_text().splitlines()) < 2):
        time.sleep(0.05)
    assert p.poll() is None, "the campaign ended before it could be killed"
    os.killpg(p.pid, signal.SIGKILL)                          # the campaign, its cluster and its cases
    p.communicate()
    done = {json.loads(line)["id"] for line in journal.read_text().splitlines()}
    assert 2 <= len(done) < 6
    all_ids = {c["id"] for c in listed(spec)}
    calls.write_text("")
    r = campaign(spec, "--out", out, "--workers", 1, "--runner", runner, "--no-plot")
    assert r.returncode == 0, r.stderr
    assert f"{len(done)} already in the table, {6 - len(done)} to run" in r.stderr
    rerun = calls.read_text().split()
    assert sorted(rerun) == sorted(all_ids - done)             # only the missing cases ran
    rows = read_csv(out / "campaign.csv")
    assert set(rows) == all_ids and all(row["status"] == "ok" for row in rows.values())
    for row in rows.values():
        assert float(row["m"]) == 2 * json.loads(row["overrides"])["plant.payload_mass"]
    calls.write_text("")
    r = campaign(spec, "--out", out, "--workers", 1, "--runner", runner, "--no-plot")
    assert r.returncode == 0 and calls.read_text() == "" and "6 already in the table, 0 to run" in r.stderr


# ---------------------------------------------------------------- end to end

METRICS = ("rms_e.0", "rms_e.1", "max_abs_u.0", "max_abs_u.1", "final_state")


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign") / "local"
    r = campaign("arm2_smoke", "--out", out, "--workers", 2)
    assert r.returncode == 0, r.stderr
    return out, r


def test_local_cluster_end_to_end(local_run, build):
    out, r = local_run
    rows = read_csv(out / "campaign.csv")
    assert len(rows) == 4 and all(row["status"] == "ok" for row in rows.values()), rows
    assert "4 to run on a LocalCluster of 2 workers" in r.stderr and "4/4 done (4 ok)" in r.stderr
    assert (out / "campaign.parquet").read_bytes()[:4] == b"PAR1" and (out / "campaign.png").exists()
    n = subprocess.run([str(VENV_BIN / "python"), "-c", "import pandas, sys; "
                        "print(len(pandas.read_parquet(sys.argv[1])))", str(out / "campaign.parquet")],
                       capture_output=True, text=True)
    assert n.stdout.strip() == "4", n.stderr
    # The paper's gain (K 41.6x larger) tracks worse at 1 kHz than the feasible one.
    by = {(o["firmware.gain"], o["firmware.phi"][0]): row for row in rows.values()
          for o in [json.loads(row["overrides"])]}
    assert all(float(by[("paper", p)]["rms_e.1"]) > float(by[("feasible", p)]["rms_e.1"]) for p in (0.25, 0.5))
    # A row is reproducible: its scenario and overrides through rcs-run alone give its figures.
    row = by[("paper", 0.25)]
    sets = [a for k, v in json.loads(row["overrides"]).items() for a in ("--set", f"{k}={json.dumps(v)}")]
    single = out.parent / "single"
    p = subprocess.run([sys.executable, str(ROOT / "host/tools/rcs_run.py"), row["scenario"], *sets, "--no-plots",
                        "--out", str(single), "--build", str(build)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    a = json.loads((single / "summary.json").read_text())["analysis"]
    assert [a["rms_e"][0], a["rms_e"][1], a["max_abs_u"][0]] == \
        [float(row["rms_e.0"]), float(row["rms_e.1"]), float(row["max_abs_u.0"])]


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def stop(p):
    if p.poll() is None:
        p.terminate()
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def test_scheduler_address_same_table(local_run, tmp_path):
    port = free_port()
    addr = f"tcp://127.0.0.1:{port}"
    logs = [open(tmp_path / n, "w") for n in ("scheduler.txt", "worker.txt")]
    sched = subprocess.Popen([str(VENV_BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port", str(port),
                              "--no-dashboard"], stdout=logs[0], stderr=subprocess.STDOUT)
    worker = None
    try:
        worker = subprocess.Popen([str(VENV_BIN / "dask"), "worker", addr, "--nworkers", "2", "--nthreads", "1",
                                   "--no-dashboard"], stdout=logs[1], stderr=subprocess.STDOUT)
        out = tmp_path / "cluster"
        r = campaign("arm2_smoke", "--out", out, "--scheduler", addr)
        assert r.returncode == 0, r.stderr + (tmp_path / "worker.txt").read_text()[-2000:]
        assert f"4 to run on {addr}" in r.stderr
    finally:
        for p in (worker, sched):
            if p is not None:
                stop(p)
        for f in logs:
            f.close()
    local, cluster = read_csv(local_run[0] / "campaign.csv"), read_csv(out / "campaign.csv")
    assert set(local) == set(cluster)
    for cid in local:    # lockstep runs are deterministic: the same figures wherever they ran
        assert [cluster[cid][m] for m in METRICS] == [local[cid][m] for m in METRICS]
        assert cluster[cid]["status"] == "ok"


def test_campaign_diff_finds_a_changed_cell(tmp_path):
    """campaign_diff on hand-written tables: equal tables agree whatever their
    wall times and hosts; one changed metric, or a missing case, is found."""
    tool = [sys.executable, str(ROOT / "host/tools/campaign_diff.py")]
    head = "id,index,status,wall_s,host,max_abs_e.0,fault_reason\n"
    for name, body in (("a", "c1,0,ok,0.5,h1,0.001,\nc2,1,fault,0.7,h1,nan,torque_limit\n"),
                       ("b", "c2,1,fault,0.9,h2,nan,torque_limit\nc1,0,ok,0.4,h2,0.001,\n"),
                       ("c", "c1,0,ok,0.5,h1,0.0010000001,\nc2,1,fault,0.7,h1,nan,torque_limit\n"),
                       ("d", "c1,0,ok,0.5,h1,0.001,\n")):
        (tmp_path / name).mkdir()
        (tmp_path / name / "campaign.csv").write_text(head + body)
    run = lambda x, y: subprocess.run(tool + [str(tmp_path / x), str(tmp_path / y)],  # noqa: E731
                                      capture_output=True, text=True, timeout=60)
    assert run("a", "b").returncode == 0
    p = run("a", "c")
    assert p.returncode == 1 and "1 cells differ" in p.stdout and "max_abs_e.0" in p.stdout, p.stdout
    p = run("a", "d")
    assert p.returncode == 1 and "1 only in" in p.stdout, p.stdout
    p = run("a", "none")
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1, p.stderr
