"""Runs one closed-loop scenario: lcm-logger, the firmware (rcs-fw) and the
simulator (rcs-sim) as separate processes on a private LCM port, so runs and
tests never hear each other. What a run is comes from its scenario file
(host/scenarios/NAME.toml, read by scenarios.py); run_scenario() runs one,
the run_* helpers name the papers' scenarios. Stdlib only."""
import itertools
import os
import signal
import subprocess
import time
from pathlib import Path

import lcmnet
import scenarios
from scenarios import excitation_eval, read_excitation  # noqa: F401 (part of this module's API)

ROOT = Path(__file__).resolve().parents[2]
_counter = itertools.count()

# A lockstep run publishes ~30,000 messages/s; with the kernel's default
# 208 KiB UDP receive buffer lcm-logger loses some when the CPUs are busy.
RECV_BUF_BYTES = 4194304
LOCKSTEP_NICE = 10


def lcm_url():
    """A multicast port of our own (pid and a counter, in 7700..15699), with
    receive buffers large enough that the logger keeps every message."""
    port = 7700 + (os.getpid() * 37 + next(_counter)) % 8000
    return f"udpm://239.255.76.67:{port}?ttl=0&recv_buf_size={RECV_BUF_BYTES}"


def check_rmem_max():
    """The kernel caps SO_RCVBUF at net.core.rmem_max: say so once if it is small."""
    try:
        rmem_max = int(Path("/proc/sys/net/core/rmem_max").read_text())
    except (OSError, ValueError):
        return None
    if rmem_max < RECV_BUF_BYTES:
        return (f"net.core.rmem_max is {rmem_max} bytes: LCM receive buffers are capped and the logger may "
                f"drop messages in lockstep runs; raise it with `sudo sysctl -w net.core.rmem_max={RECV_BUF_BYTES}`")
    return None


class RunError(RuntimeError):
    pass


def _wait_logger(url, path, timeout_s, created=False):
    """Until the logger listens: rcs-logger creates its file then (created);
    for lcm-logger, publishes LOGGER_PROBE until the log file grows."""
    t_end = time.monotonic() + timeout_s
    if created:
        while time.monotonic() < t_end:
            if path.exists():
                return True
            time.sleep(0.005)
        return False
    peer = lcmnet.Peer(url)
    try:
        while time.monotonic() < t_end:
            peer.publish("LOGGER_PROBE", b"probe")
            time.sleep(0.05)
            if path.exists() and path.stat().st_size > 0:
                return True
        return False
    finally:
        peer.close()


def _realtime_priority(prio):
    """preexec_fn: SCHED_FIFO at prio (a realtime run on a busy machine); if the
    kernel refuses (no CAP_SYS_NICE) the program runs at its normal priority."""
    def set_fifo():
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(prio))
        except (OSError, AttributeError):
            pass
    return set_fifo


def fifo_available():
    """True if this process may use SCHED_FIFO (checked in a child)."""
    try:
        return subprocess.run(["/usr/bin/python3", "-c", "import os; os.sched_setscheduler(0, os.SCHED_FIFO, "
                               "os.sched_param(1))"], capture_output=True, timeout=10).returncode == 0
    except (OSError, subprocess.TimeoutExpired):
        return False


# How long run() waits for the firmware's CTRL_CONFIG (an emulated M4F spends
# minutes of wall time on the gain design at boot: host/tools/mcu_budgets.py).
ANNOUNCE_TIMEOUT_S = 30.0


def wait_announced(url_or_listener, fw, timeout_s=30.0):
    """Waits until the firmware process fw announces itself on CTRL_CONFIG (or
    exits, or timeout_s passes): start the plant after it, so the firmware hears
    every channel from the first message on (LCM 1.3.1 allocates once per new
    channel name in its receive thread). Closes the listener."""
    listener = lcmnet.Peer(url_or_listener) if isinstance(url_or_listener, str) else url_or_listener
    try:
        t_end = time.monotonic() + timeout_s
        while fw.poll() is None and time.monotonic() < t_end:
            if any(ch == "CTRL_CONFIG" for ch, _ in listener.receive(0.05)):
                return True
        return False
    finally:
        listener.close()


def commands(fw_args, sim_args, build, duration_s, clock, robot, url, fw_cmd_prefix=None):
    """(rcs-fw command, rcs-sim command) of a run: the robot, clock, duration
    and LCM URL (None: none, rcs-batch), then the scenario's options (a later option wins)."""
    common = ["--robot", robot, "--clock", clock, "--duration", str(duration_s)] + (["--lcm-url", url] if url else [])
    fw_cmd = list(fw_cmd_prefix or [str(Path(build) / "bin/rcs-fw")]) + common + list(fw_args)
    sim_cmd = [str(Path(build) / "bin/rcs-sim")] + common + list(sim_args)
    return fw_cmd, sim_cmd


def _stop(procs, sig=signal.SIGTERM, timeout_s=5):
    """Stops the programs still running: sig, then SIGKILL after timeout_s."""
    for p in procs:
        if p.poll() is None:
            p.send_signal(sig)
    for p in procs:
        try:
            p.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def run(log_path, fw_args, sim_args, build="build", duration_s=4.0, clock="lockstep",
        robot="host/robots/arm2.robot", fw_env=None, timeout_s=120, url=None, rt_priority=None, fw_cmd_prefix=None):
    """Returns a dict with the exit codes and stderr of both programs and the log path.
    rt_priority: run the logger, firmware and simulator under SCHED_FIFO at this
    priority (realtime runs on a shared machine; None: normal scheduling).
    fw_cmd_prefix: the controller's program and its own arguments instead of
    rcs-fw (rcs-mcu --image ELF: the firmware image on an emulated MCU); it
    takes rcs-fw's options. Whatever happens (an error, Ctrl-C), no program
    of the run is left running."""
    build = Path(build) if Path(build).is_absolute() else ROOT / build
    log_path = Path(log_path)
    log_path.parent.mkdir(parents=True, exist_ok=True)
    if log_path.exists():
        log_path.unlink()
    url = url or lcm_url()
    env = dict(os.environ, LCM_DEFAULT_URL=url)
    robot = str(ROOT / robot) if not Path(robot).is_absolute() else robot
    # rcs-logger (host/logger): lcm-logger's format without its 30-message
    # queue, which drops messages of a lockstep run on a busy machine.
    rcs_logger = build / "bin/rcs-logger"
    logger_cmd = ([str(rcs_logger), "--quiet", "--lcm-url", url, str(log_path)] if rcs_logger.exists()
                  else ["lcm-logger", "-q", "-f", "--lcm-url", url, str(log_path)])
    fw_cmd, sim_cmd = commands(fw_args, sim_args, build, duration_s, clock, robot, url, fw_cmd_prefix)
    rt = _realtime_priority(rt_priority) if rt_priority else None
    programs = []
    logger = subprocess.Popen(logger_cmd, preexec_fn=rt,
                              env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        if not _wait_logger(url, log_path, 10.0, created=rcs_logger.exists()):
            raise RunError(f"{logger_cmd[0]} did not start (nothing logged after 10 s)")
        # Lockstep runs as fast as the CPUs allow; at a lower priority than the
        # logger, so a busy machine slows the run down instead of starving
        # lcm-logger (whose socket then drops messages).
        lower = (lambda: os.nice(LOCKSTEP_NICE)) if clock == "lockstep" else rt
        listener = lcmnet.Peer(url)
        fw = subprocess.Popen(fw_cmd, env=dict(env, **(fw_env or {})), preexec_fn=lower,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        programs.append(fw)
        wait_announced(listener, fw, ANNOUNCE_TIMEOUT_S)   # the plant starts once the firmware listens
        sim = subprocess.Popen(sim_cmd, env=env, preexec_fn=lower,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        programs.append(sim)
        try:
            sim_out, sim_err = sim.communicate(timeout=timeout_s)
            if sim.returncode != 0 and fw.poll() is None:
                fw.terminate()          # no plant: do not wait out the firmware's timeout
            fw_out, fw_err = fw.communicate(timeout=15)
        except subprocess.TimeoutExpired:
            for p in (fw, sim):
                p.kill()
            raise RunError(f"scenario timed out after {timeout_s} s: {' '.join(fw_cmd)}")
        # rcs-logger drains its socket when stopped; lcm-logger may still hold
        # the last messages in its queue
        time.sleep(0.05 if rcs_logger.exists() else 0.3)
    finally:
        _stop(programs)
        _stop([logger], signal.SIGINT)
    return {"log": str(log_path), "url": url, "fw_rc": fw.returncode, "sim_rc": sim.returncode,
            "fw_stderr": fw_err, "sim_stderr": sim_err, "fw_cmd": fw_cmd, "sim_cmd": sim_cmd}


def run_scenario(log_path, scn, build="build", fw_extra=(), sim_extra=(), overrides=(), **kw):
    """One run of a scenario file (host/scenarios/NAME.toml, a name, a path or a
    scenarios.Scenario) with `section.key=value` overrides; kw: run()'s
    keyword arguments, over the file's robot, duration and clock."""
    scn = scn if isinstance(scn, scenarios.Scenario) else scenarios.load(scn, overrides)
    args = scn.run_kwargs()
    args.update({k: v for k, v in kw.items() if v is not None})
    return run(log_path, scn.fw_args() + list(fw_extra), scn.sim_args() + list(sim_extra), build=build, **args)


def batch_command(log_path, fw_args, sim_args, build="build", duration_s=4.0, clock="lockstep",
                  robot="host/robots/arm2.robot", profile=False):
    """rcs-batch's command of a run: the same rcs-fw and rcs-sim options as run() gives the two programs."""
    build = Path(build) if Path(build).is_absolute() else ROOT / build
    robot = str(ROOT / robot) if not Path(robot).is_absolute() else robot
    fw_cmd, sim_cmd = commands(fw_args, sim_args, build, duration_s, clock, robot, None)
    own = ["--log", str(log_path)] if log_path else []
    return ([str(build / "bin/rcs-batch")] + own + (["--profile"] if profile else []) +
            ["--fw"] + fw_cmd[1:] + ["--sim"] + sim_cmd[1:])


def run_batch(log_path, fw_args, sim_args, build="build", duration_s=4.0, clock="lockstep",
              robot="host/robots/arm2.robot", timeout_s=120, **_unused):
    """run() in one process (rcs-batch): the same dict; the exit codes are
    rcs-batch's split back into the firmware's (3: fault) and the plant's."""
    log_path = Path(log_path)
    log_path.parent.mkdir(parents=True, exist_ok=True)
    cmd = batch_command(log_path, fw_args, sim_args, build, duration_s, clock, robot)
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        raise RunError(f"batch run timed out after {timeout_s} s: {' '.join(cmd)}") from None
    lines = p.stderr.splitlines(keepends=True)
    fw_err = "".join(x for x in lines if x.startswith("rcs-fw"))
    sim_err = "".join(x for x in lines if not x.startswith("rcs-fw"))
    fw_rc = 3 if p.returncode == 3 else 0 if p.returncode in (0, 4) else p.returncode
    sim_rc = 0 if p.returncode in (0, 3) else p.returncode
    return {"log": str(log_path), "url": None, "fw_rc": fw_rc, "sim_rc": sim_rc, "rc": p.returncode,
            "fw_stderr": fw_err, "sim_stderr": sim_err, "fw_cmd": cmd, "sim_cmd": cmd}


def run_scenario_batch(log_path, scn, build="build", overrides=(), **kw):
    """run_scenario() through rcs-batch."""
    scn = scn if isinstance(scn, scenarios.Scenario) else scenarios.load(scn, overrides)
    args = scn.run_kwargs()
    args.update({k: v for k, v in kw.items() if v is not None})
    return run_batch(log_path, scn.fw_args(), scn.sim_args(), build=build, **args)


def run_arm2_paper(log_path, controller, gain, build="build", clock=None, duration_s=None,
                   fw_extra=(), sim_extra=(), fw_env=None, timeout_s=120, fw_cmd_prefix=None):
    """The Section 4 scenario (arm2_pi_sat) with one controller (smc_sgn, smc_sat, smc_pi_sat) and gain."""
    return run_scenario(log_path, "arm2_pi_sat", build, fw_extra, sim_extra,
                        [f"firmware.controller={controller}", f"firmware.gain={gain}"], clock=clock,
                        duration_s=duration_s, fw_env=fw_env, timeout_s=timeout_s, fw_cmd_prefix=fw_cmd_prefix)


def run_puma(log_path, controller, build="build", clock=None, duration_s=None, fw_extra=(), sim_extra=(),
             fw_env=None, timeout_s=120, fw_cmd_prefix=None):
    """The Puma 560 tracking scenario with smc_pi_sat or ctc (puma560_pi_sat, puma560_ctc)."""
    return run_scenario(log_path, "puma560_" + controller.replace("smc_", ""), build, fw_extra, sim_extra,
                        clock=clock, duration_s=duration_s, fw_env=fw_env, timeout_s=timeout_s,
                        fw_cmd_prefix=fw_cmd_prefix)


def run_tendon(log_path, output, build="build", clock=None, duration_s=None, fw_extra=(), sim_extra=(),
               fw_env=None, timeout_s=120, fw_cmd_prefix=None):
    """Computed torque control of alpha1, alpha2 or gamma of the X-joint robot (tendon_ctc_alpha2)."""
    return run_scenario(log_path, "tendon_ctc_alpha2", build, fw_extra, sim_extra, [f"firmware.output={output}"],
                        clock=clock, duration_s=duration_s, fw_env=fw_env, timeout_s=timeout_s,
                        fw_cmd_prefix=fw_cmd_prefix)


def run_tendon_open_loop(log_path, pulley_radius_m=None, build="build", duration_s=None, tensions=None):
    """The tendon paper's open-loop step (Fig. 2, tendon_open_loop): from rest at
    alpha = 0 (the equilibrium of [10, 10] N) the tensions step to [20, 10] N at t = 0."""
    sets = [] if pulley_radius_m is None else [f"plant.pulley_radius={float(pulley_radius_m)!r}"]
    sets += [] if tensions is None else [f"firmware.tensions={tensions}"]
    return run_scenario(log_path, "tendon_open_loop", build, overrides=sets, duration_s=duration_s)


# Excitation runs for parameter identification: the firmware plays a
# Fourier excitation (host/robots/*.exc, --trajectory fourier) and the
# simulator starts at rest at its q(0), with sensors and friction as asked
# (host/scenarios/excite_ROBOT.toml, ident_*.toml).
def excitation_start(path):
    """q(0) of a joint excitation (where the plant must start, at rest)."""
    return excitation_eval(read_excitation(path), 0.0)[0]


def excitation_period_s(path):
    return 1.0 / read_excitation(path)["base_frequency_hz"]


def _excitation_controller(robot):
    """rcs-fw's controller options for tracking an excitation (excite_ROBOT.toml
    without its trajectory, which run_excitation names)."""
    fw = scenarios.load(f"excite_{robot}").section("firmware")
    return scenarios.options({k: v for k, v in fw.items() if k not in ("trajectory", "excitation", "cycles")})


# Controller settings for tracking an excitation, per robot file name.
EXCITATION_FW = {robot: _excitation_controller(robot) for robot in ("arm2", "puma560", "xjoint2")}


def run_excitation(log_path, excitation, robot="host/robots/arm2.robot", cycles=1, duration_s=None,
                   build="build", fw_extra=(), sim_extra=(), clock="lockstep", fw_env=None, timeout_s=300):
    """One excitation run: rcs-fw --trajectory fourier --excitation FILE, rcs-sim
    from rest at q(0) (arms; the tendon robot starts at alpha = 0). sim_extra
    carries the sensor/friction options (--encoder-counts, --tau-noise-nm, ..).
    Returns run()'s dict plus the excitation's start q and duration."""
    excitation = Path(excitation) if Path(excitation).is_absolute() else ROOT / excitation
    exc = read_excitation(excitation)
    period = 1.0 / exc["base_frequency_hz"]
    duration_s = cycles * period if duration_s is None else duration_s
    name = Path(robot).stem
    fw_args = list(EXCITATION_FW.get(name, [])) + ["--trajectory", "fourier", "--excitation", str(excitation),
                                                  "--cycles", str(int(cycles))] + list(fw_extra)
    sim_args = list(sim_extra)
    q_start = None
    if exc.get("kind", "joint") == "joint":
        q_start = excitation_eval(exc, 0.0)[0]
        sim_args = ["--q0", ",".join(repr(x) for x in q_start)] + sim_args
    res = run(log_path, fw_args, sim_args, build=build, duration_s=duration_s, clock=clock, robot=robot,
              fw_env=fw_env, timeout_s=timeout_s)
    res.update(q_start=q_start, duration_s=duration_s, excitation=str(excitation))
    return res


# `make ident-record`: the identification logs, each a training run and a
# held-out validation run (another excitation and another noise seed).
ARM2_IDENT_SIM = scenarios.options(scenarios.load("ident_arm2").section("plant"))
ARM2_PAYLOAD_SIM = scenarios.options(scenarios.load("ident_arm2_payload").section("plant"))[len(ARM2_IDENT_SIM):]
PUMA_IDENT_SIM = scenarios.options(scenarios.load("ident_puma560").section("plant"))
TENDON_IDENT_SIM = scenarios.options(scenarios.load("ident_xjoint2").section("plant"))
IDENT_RUNS = [
    # name, robot, excitation, cycles, sim options
    ("arm2", "arm2", "arm2_excitation", 2, ARM2_IDENT_SIM),
    ("arm2_payload", "arm2", "arm2_excitation", 2, ARM2_IDENT_SIM + ARM2_PAYLOAD_SIM),
    ("puma560", "puma560", "puma560_excitation", 2, PUMA_IDENT_SIM),
    ("xjoint2", "xjoint2", "xjoint2_excitation", 2, TENDON_IDENT_SIM),
]


def record_ident_logs(out_dir, build="build", progress=print):
    """Records out_dir/NAME_train.lcmlog and NAME_val.lcmlog for every run of
    IDENT_RUNS and out_dir/manifest.json (what each log is). Returns 0, or 1
    naming the first run that failed."""
    import json
    out_dir = Path(out_dir) if Path(out_dir).is_absolute() else ROOT / out_dir
    out_dir.mkdir(parents=True, exist_ok=True)
    warn = check_rmem_max()
    if warn:
        progress(f"ident-record: note: {warn}")
    manifest = []
    jobs = [(name, robot, exc, cycles, sim, part) for name, robot, exc, cycles, sim in IDENT_RUNS
            for part in ("train", "val")]
    for i, (name, robot, exc, cycles, sim, part) in enumerate(jobs, 1):
        exc_file = f"host/robots/{exc}{'_val' if part == 'val' else ''}.exc"
        seed = "1" if part == "train" else "2"
        cyc = cycles if part == "train" else 1
        log = out_dir / f"{name}_{part}.lcmlog"
        progress(f"ident-record [{i}/{len(jobs)}] {log.name}: {exc_file} x {cyc}, sim {' '.join(sim)} --seed {seed}")
        t0 = time.monotonic()
        res = run_excitation(log, exc_file, robot=f"host/robots/{robot}.robot", cycles=cyc, build=build,
                             sim_extra=list(sim) + ["--seed", seed])
        if res["fw_rc"] != 0 or res["sim_rc"] != 0:
            progress(f"ident-record: {log.name} failed (rcs-fw {res['fw_rc']}, rcs-sim {res['sim_rc']}):\n"
                     f"{res['fw_stderr']}{res['sim_stderr']}")
            return 1
        progress(f"ident-record   {res['duration_s']:g} plant s in {time.monotonic() - t0:.1f} s, "
                 f"{log.stat().st_size / 1e6:.1f} MB")
        manifest.append({"log": log.name, "robot": robot, "part": part, "excitation": exc_file, "cycles": cyc,
                         "duration_s": res["duration_s"], "q_start_rad": res["q_start"],
                         "sim_args": res["sim_cmd"][1:], "fw_args": res["fw_cmd"][1:]})
    (out_dir / "manifest.json").write_text(json.dumps(manifest, indent=1) + "\n")
    progress(f"ident-record: {len(jobs)} logs and manifest.json in {out_dir}")
    return 0
