"""The cells of the fault matrix: what each fault injects, how a run
of a robot's controller is made and judged, and the log completeness check
every run passes. Used by tests/integration/test_fault_matrix.py (LCM) and
tests/hil/test_hil_fault_matrix.py (CAN, in the VM).

Outcomes: "tracking" (no fault; the figure, max |e| after the settle time,
within `factor` of the clean run's) or "fault:REASON" (the firmware's
fault_reason, within `ticks` of the injection). rcs-fw exits 0 without a
fault and 3 with one; rcs-sim exits 0 in both (it plays on with the safe
commands); anything else, or a signal, is a crash."""
import fcntl
import json
import math
import os
import re
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("RCS_BUILD", ROOT / "build"))
sys.path.insert(0, str(ROOT / "host" / "tools"))
sys.path.insert(0, str(BUILD / "gen" / "py"))
import analyze_run  # noqa: E402
import lcmlog  # noqa: E402
import scenario  # noqa: E402
import scenarios  # noqa: E402

# The matrix: host/scenarios/campaigns/fault_matrix.toml (robots, cells, the CAN variant).
MATRIX_FILE = ROOT / "host/scenarios/campaigns/fault_matrix.toml"
MATRIX = tomllib.loads(MATRIX_FILE.read_text())
ROBOTS = tuple(MATRIX["robot"])
SCENARIO = {r: v["scenario"] for r, v in MATRIX["robot"].items()}
T_FAULT_S = {r: v["fault_time_s"] for r, v in MATRIX["robot"].items()}
RUN_S = {r: v["duration_s"] for r, v in MATRIX["robot"].items()}
SETTLE_S = {r: v["settle_s"] for r, v in MATRIX["robot"].items()}
PAYLOAD_KG = {r: v["payload_step_kg"] for r, v in MATRIX["robot"].items()}
CAN_T_FAULT_S = {r: v["fault_time_s"] for r, v in MATRIX["can"]["robot"].items()}
CAN_RUN_S = {r: v["duration_s"] for r, v in MATRIX["can"]["robot"].items()}
CAN_SUBSTEPS = {r: v["substeps"] for r, v in MATRIX["can"]["robot"].items()}
CAN_FAULTS = tuple(MATRIX["can"]["cells"])
FAULTS = MATRIX["cell"]              # the LCM cells, in matrix order
NAN_TICKS = FAULTS["nan"]["faults"]["inject_nan_ticks"]
SILENCE = {"at": FAULTS["silence"]["faults"]["inject_silence_at"],
           "ms": FAULTS["silence"]["faults"]["inject_silence_ms"], "run_s": FAULTS["silence"]["duration_s"]}
# rcs-fw's defaults the outcomes are stated in: --stale-ticks, --frozen-ticks
# (a frozen state faults on the 20th; a tick bound with a margin of 5 for a
# state that happens to repeat).
STALE_TICKS = 20
FROZEN_TICKS = 20
FREEZE_REASONS = ("frozen_state",)


def spec(robot, fault, transport="lcm"):
    """A cell's injection (rcs-sim options in "sim"), clock and expected outcome."""
    s = {"faults": {}, "expect": "tracking"}
    for layer in (FAULTS.get(fault, {}), MATRIX["robot"][robot].get("cell", {}).get(fault, {}),
                  MATRIX["can"].get("cell", {}).get(fault, {}) if transport == "can" else {}):
        s.update(layer)
    t = (CAN_T_FAULT_S if transport == "can" else T_FAULT_S)[robot]
    named = {"fault_time": t, "payload_step_kg": PAYLOAD_KG[robot]}
    faults = {k: named.get(v, v) if isinstance(v, str) else v for k, v in s.pop("faults").items()}
    if transport == "can":
        faults["substeps"] = CAN_SUBSTEPS[robot]
    s["sim"] = scenarios.options(faults)
    return s


def firmware_has(reason, build=BUILD):
    """True if this rcs-fw build knows the fault reason (its name is in the binary)."""
    return reason.encode() in (Path(build) / "bin/rcs-fw").read_bytes()


def run_cell(build, tmp, robot, fault, transport="lcm"):
    """One run of robot's controller under the fault; returns the cell dict."""
    s = spec(robot, fault)
    sim = list(s["sim"])
    clock = s.get("clock", "lockstep")
    dur = s.get("duration_s", RUN_S[robot])
    log = Path(tmp) / f"{robot}_{fault}.lcmlog"
    kw = dict(build=build, clock=clock, duration_s=dur, sim_extra=sim, fw_extra=s.get("fw", []))
    if clock == "realtime":
        # SCHED_FIFO where allowed: the freshness count is about the injected
        # silence, not the machine's scheduling (checked anyway: see judge);
        # no overrun budget, which a burst of machine noise could fault first
        kw["fw_extra"] = list(kw["fw_extra"]) + ["--overrun-budget", "-1"]
        res = _run(robot, log, rt_priority=20, **kw)
    else:
        res = _run(robot, log, **kw)
    cell = {"robot": robot, "fault": fault, "transport": transport, "clock": clock, "duration_s": dur,
            "sim_args": sim, "expect": s["expect"], "res": res}
    cell.update(measure(res["log"], robot))
    cell["fw_rc"], cell["sim_rc"] = res["fw_rc"], res["sim_rc"]
    cell["fw_stderr"], cell["sim_stderr"] = res["fw_stderr"], res["sim_stderr"]
    m = re.search(r"overruns=(\d+)", res["sim_stderr"] or "")
    cell["sim_overruns"] = int(m.group(1)) if m else None
    return cell


def robot_args(robot, root=scenarios.ROOT):
    """(robot file, rcs-fw args, rcs-sim args) of each robot's controller run (paths under root)."""
    scn = scenarios.load(SCENARIO[robot])
    return scn.robot_file(root), scn.fw_args(root), scn.sim_args(root)


def _run(robot, log, **kw):
    path, fw, sim = robot_args(robot)
    return scenario.run(log, fw + list(kw.pop("fw_extra")), sim + list(kw.pop("sim_extra")), robot=path, **kw)


# ---------------------------------------------------------------- the log

def read_log(path):
    """{channel: [decoded messages in log order]} of the channels we check."""
    from rcs import (arm_command_t, arm_setpoint_t, arm_state_t, controller_status_t, param_set_t,
                     sim_status_t, tendon_command_t, tendon_setpoint_t)
    types = {"ARM_STATE": arm_state_t, "ARM_TRUTH": arm_state_t, "ARM_COMMAND": arm_command_t,
             "ARM_SETPOINT": arm_setpoint_t, "CTRL_STATUS": controller_status_t, "SIM_STATUS": sim_status_t,
             "SIM_FAULTS": param_set_t, "TENDON_COMMAND": tendon_command_t, "TENDON_SETPOINT": tendon_setpoint_t,
             "PLANT_CONFIG": param_set_t}
    out = {ch: [] for ch in types}
    reader = lcmlog.LogReader(str(path))
    for ev in reader:
        if ev.channel in types:
            out[ev.channel].append(types[ev.channel].decode(ev.data))
    out["_event_number_gaps"] = reader.event_number_gaps
    return out


def counter_gaps(msgs):
    """Missing values of a per-message counter (seq 0, 1, 2, ..): messages lost."""
    seqs = sorted(m.seq for m in msgs)
    if not seqs:
        return {"count": 0, "missing": 0, "duplicates": 0}
    return {"count": len(seqs), "first": seqs[0], "last": seqs[-1],
            "missing": seqs[-1] - seqs[0] + 1 - len(set(seqs)), "duplicates": len(seqs) - len(set(seqs))}


def faults_counts(msgs):
    return dict(zip(msgs["SIM_FAULTS"][-1].names, msgs["SIM_FAULTS"][-1].values)) if msgs["SIM_FAULTS"] else {}


def measure(log, robot):
    """Outcome, figure and the log's accounting of one run."""
    msgs = read_log(log)
    tendon = robot.startswith("xjoint")
    st = msgs["CTRL_STATUS"][-1] if msgs["CTRL_STATUS"] else None
    fault = st is not None and st.state_name == "fault"
    first_fault = next((s for s in msgs["CTRL_STATUS"] if s.state_name == "fault"), None)
    cmd_ch, sp_ch = ("TENDON_COMMAND", "TENDON_SETPOINT") if tendon else ("ARM_COMMAND", "ARM_SETPOINT")
    cmds = msgs[cmd_ch]
    safe = [c for c in cmds if c.mode != 0]
    out = {"outcome": f"fault:{st.fault_reason}" if fault else ("tracking" if st else "no status"),
           "fault_reason": st.fault_reason if fault else None,
           "first_safe_command_state_seq": safe[0].state_seq if safe else None,
           "safe_commands": len(safe),
           "counts": faults_counts(msgs)}
    if tendon:
        out["figure"] = _tendon_figure(msgs, safe)
        out["figure_name"] = "max |q_d - alpha_2| (ARM_TRUTH) before any fault, deg"
        out["gaps"] = {"ARM_TRUTH": _tick_gaps(msgs["ARM_TRUTH"]), "ARM_STATE": _tick_gaps(msgs["ARM_STATE"])}
    else:
        a = analyze_run.analyze_log(str(log), settle_s=SETTLE_S[robot])
        key = "max_abs_e_after_0_5s" if SETTLE_S[robot] == 0.5 else "max_abs_e_after_0_2s"
        # the figure before a fault (the safe reaction is not tracking)
        t_fault_us = safe[0].t_us if safe else (first_fault.t_us if first_fault else None)
        out["figure"] = max(a[key]) if not fault else _max_e_before_fault(log, robot, t_fault_us)
        out["figure_name"] = f"max |e| after {SETTLE_S[robot]} s, rad (max over joints)"
        out["gaps"] = {k: {f: v.get(f) for f in ("missing", "duplicates", "count")} for k, v in a["gaps"].items()}
    out["messages"] = {ch: counter_gaps(msgs[ch]) for ch in (cmd_ch, sp_ch, "CTRL_STATUS", "SIM_STATUS")}
    out["num_state_msgs"] = len(msgs["ARM_STATE"])
    out["event_number_gaps"] = [list(g) for g in msgs["_event_number_gaps"]]
    out["status"] = ({f: getattr(st, f) for f in ("ticks", "fresh_ticks", "bridged_ticks", "states_received",
                                                   "states_rejected", "states_malformed", "commands_sent",
                                                   "torque_clamps", "link_quality", "overruns", "frames_other")}
                    if st else None)
    out["first_fault_status"] = ({f: getattr(first_fault, f) for f in ("t_us", "ticks", "fresh_ticks",
                                                                        "bridged_ticks", "states_received")}
                                 if first_fault else None)
    out["ticks_to_fault"] = ticks_to_fault(out, msgs, cmds)
    if out["ticks_to_fault"] is None and not cmds and first_fault is not None:   # CAN: no commands on LCM
        out["ticks_to_fault"] = _ticks_to_fault_from_setpoints(out, msgs[sp_ch], first_fault, st)
    sim = msgs["SIM_STATUS"][-1] if msgs["SIM_STATUS"] else None
    out["sim_commands_received"] = sim.commands_received if sim else None
    return out


def _ticks_to_fault_from_setpoints(cell, sps, first_fault, last_status):
    """Over CAN the commands are not on LCM; the setpoints are, one per tick
    once the first state is in (per-message seq): the fault tick's setpoint is
    number first_fault.ticks - c - 1, c the ticks before the first state.
    NaN and frozen sensor: the state it answered from the first injected one;
    silence (bus-off): the ticks since the answer to the last state before."""
    c = cell["counts"]
    if not sps:
        return None
    before = last_status.ticks - len(sps)
    fault_sp = first_fault.ticks - before - 1
    for key in ("nan_tick", "freeze_tick"):
        if c.get(key, -1) >= 0:
            m = next((m for m in sps if m.seq == fault_sp), None)
            return None if m is None else int(m.state_seq - c[key])
    if c.get("silence_tick", -1) < 0:
        return None
    last = int(c["last_sent_before_silence"])
    answer = next((m.seq for m in sps if m.state_seq == last), None)
    return None if answer is None else int(fault_sp - answer)


def _tendon_figure(msgs, safe, output=1):
    """The true error of the controlled output: the setpoint answering state k
    against ARM_TRUTH k (a frozen sensor hides the error from the firmware)."""
    truth = {m.seq: m.q_rad[output] for m in msgs["ARM_TRUTH"]}
    end = safe[0].state_seq if safe else math.inf
    e = [abs(sp.q_d_rad - truth[sp.state_seq]) for sp in msgs["TENDON_SETPOINT"]
         if sp.state_seq in truth and sp.state_seq < end]
    return math.degrees(max(e)) if e else None


def _tick_gaps(states):
    seqs = sorted({m.seq for m in states})
    return {"count": len(states), "duplicates": len(states) - len(seqs),
            "missing": (seqs[-1] - seqs[0] + 1 - len(seqs)) if seqs else 0}


def _max_e_before_fault(log, robot, t_fault_us):
    r = analyze_run.analyze_log(str(log), settle_s=SETTLE_S[robot], keep_series=True)
    t, e = r["series"]["t"], r["series"]["e"]
    t_end = t_fault_us * 1e-6 if t_fault_us is not None else math.inf
    m = (t >= SETTLE_S[robot]) & (t < t_end)
    import numpy as np
    return float(np.nanmax(np.abs(e[m]))) if m.any() else None


def ticks_to_fault(cell, msgs, cmds):
    """Ticks of the firmware from the injection to its first safe command:
    NaN: states from the first NaN state to the one answered safe (0: that
    very state); silence: the firmware's ticks without a fresh state before
    the fault (its commands after the answer to the last state before the
    silence, up to and including the first safe one)."""
    c = cell["counts"]
    if not cell["safe_commands"]:
        return None
    first_safe = next(i for i, m in enumerate(cmds) if m.mode != 0)
    if c.get("nan_tick", -1) >= 0:
        return int(cmds[first_safe].state_seq - c["nan_tick"])
    if c.get("silence_tick", -1) >= 0:
        last = int(c["last_sent_before_silence"])
        idx = [i for i, m in enumerate(cmds) if m.state_seq == last]
        return first_safe - idx[0] if idx and idx[0] < first_safe else None
    if c.get("freeze_tick", -1) >= 0:
        return int(cmds[first_safe].state_seq - c["freeze_tick"])
    return None


# ---------------------------------------------------------------- checks

def check_run(cell):
    """No crash, and nothing lost from the log."""
    ctx = f"{cell['robot']}/{cell['fault']}: rcs-fw {cell['fw_rc']}, rcs-sim {cell['sim_rc']}\n" \
          f"{cell['fw_stderr'][-1500:]}{cell['sim_stderr'][-1500:]}"
    assert cell["sim_rc"] == 0, ctx
    assert cell["fw_rc"] == (3 if cell["outcome"].startswith("fault:") else 0), ctx
    check_log_complete(cell, ctx)


def check_log_complete(cell, ctx=""):
    """Every message sent is in the log (rcs-logger keeps everything):
    ARM_TRUTH has every plant tick (in realtime, but the ticks the simulator
    skipped on an overrun, which it never sent: counted in its summary);
    the firmware's commands and setpoints and both status streams carry
    their own message counters, which must have no hole, and the command
    count is the firmware's commands_sent; the sensed states logged (LCM)
    are the ones the injector sent."""
    g = cell["gaps"]
    skipped = (cell["sim_overruns"] or 0) if cell["clock"] == "realtime" else 0
    # (skipped ticks at the end are outside the logged span: missing may be less)
    assert g["ARM_TRUTH"]["missing"] <= skipped and g["ARM_TRUTH"]["duplicates"] == 0, (g["ARM_TRUTH"], skipped, ctx)
    assert not cell["event_number_gaps"], ctx
    for ch, m in cell["messages"].items():
        if cell["transport"] == "can" and ch.endswith("COMMAND"):
            continue            # over CAN the commands are frames on the bus, not LCM messages
        assert m["missing"] == 0 and m["duplicates"] == 0, (ch, m, ctx)
        assert m["count"] > 0 or ch.endswith("SETPOINT"), (ch, m, ctx)
    if cell["transport"] == "can":
        # every command frame set the firmware sent reached the plant (lockstep:
        # all of them; realtime: the last few may come after the plant's end)
        sent, got = cell["status"]["commands_sent"], cell["sim_commands_received"]
        # (the answer to the final state comes after the plant's end)
        # (and the states flushed at the end by a delay)
        # (realtime: the firmware's own clock runs on after the plant's end, a
        # few ticks, more under TCG: measured 12; bounded by the stale limit)
        # (lockstep: every tick answers a state received, and the run ends on
        # the state that carries the plant's end time)
        st = cell["status"]
        late = (1 + int(cell["counts"].get("flushed_at_end", 0))
                if cell["clock"] == "lockstep" else STALE_TICKS + 5)
        if cell["clock"] == "lockstep":   # no tick waited out the lockstep timeout (states
            # flushed together at the end are received, one tick answers them)
            assert st["ticks"] <= st["states_received"], (st["ticks"], st["states_received"], ctx)
        assert sent - late <= got <= sent, (sent, got, ctx)
        return
    cmd = next(v for k, v in cell["messages"].items() if k.endswith("COMMAND"))
    assert cmd["count"] == cell["status"]["commands_sent"], (cmd, cell["status"], ctx)
    if cell["transport"] == "lcm":
        sent = cell["counts"].get("states_sent")
        if sent is not None:
            assert cell["num_state_msgs"] == sent, (cell["num_state_msgs"], cell["counts"], ctx)
        elif cell["clock"] == "lockstep":
            assert cell["num_state_msgs"] == g["ARM_TRUTH"]["count"], ctx


def disturbed_realtime_miss(cell, ref):
    """True for a real-time cell that misses its stated outcome while rcs-fw or
    rcs-sim counted overruns: the machine, not the fault, set the timing."""
    if cell["clock"] != "realtime":
        return False
    m = re.search(r"overruns (\d+)", cell["fw_stderr"] or "")
    if not ((m and int(m.group(1)) > 0) or (cell["sim_overruns"] or 0) > 0):
        return False
    try:
        judge(dict(cell, _ref=ref), ref)
        return False
    except AssertionError:
        return True


def judge(cell, ref):
    """The cell's stated outcome."""
    exp = spec(cell["robot"], cell["fault"], cell["transport"])
    ctx = f"{cell['robot']}/{cell['fault']}: {cell['outcome']}, figure {cell['figure']} (clean {ref['figure']}), " \
          f"ticks_to_fault {cell['ticks_to_fault']}, counts {cell['counts']}\n{cell['fw_stderr'][-800:]}"
    want = exp["expect"]
    c = cell["counts"]
    if want == "tracking":
        assert cell["outcome"] == "tracking", ctx
        assert cell["figure"] <= exp["factor"] * ref["figure"], ctx
    elif want == "degrades":
        # stated, not bounded: no crash, complete log, and what it did is recorded
        assert cell["outcome"] == "tracking" or cell["outcome"].startswith("fault:"), ctx
    elif want == "fault:frozen":
        # Without the check the frozen q/qd stay inside every limit and the
        # command settles to a bounded constant while the true arm runs away
        # (measured before frozen_state: arm2 true max |e| 188 rad).
        assert cell["outcome"].split(":", 1)[-1] in FREEZE_REASONS, ctx
        assert cell["ticks_to_fault"] is not None and cell["ticks_to_fault"] <= FROZEN_TICKS + 5, ctx
    else:
        assert cell["outcome"] == want, ctx
        assert cell["ticks_to_fault"] is not None and 0 <= cell["ticks_to_fault"] <= exp["ticks"], ctx
    # what was injected is in the log
    name = {"drop5": "injected_drops", "duplicate5": "injected_duplicates", "reorder5": "injected_reorders",
            "delay1": "injected_delayed", "delay3": "injected_delayed", "freeze": "injected_frozen",
            "nan": "injected_nans", "payload_step": "injected_payload_steps", "silence": "injected_silenced",
            "bus_off": "injected_silenced"}.get(cell["fault"])
    if name:
        assert c.get(name, 0) > 0, ctx
    # states rejected by the firmware: duplicates and the older one of each swap
    if cell["fault"] in ("duplicate5", "reorder5") and cell["clock"] == "lockstep":
        n = c["injected_duplicates"] if cell["fault"] == "duplicate5" else c["injected_reorders"]
        assert cell["status"]["states_rejected"] == n, ctx


def record(build, cell, ref, path=None):
    """Adds the cell to $RCS_BUILD/fault_matrix.json (one row per robot, fault, transport)."""
    path = Path(path or Path(build) / "fault_matrix.json")
    # the LCM and the CAN rows come from two pytest processes running side by side
    with open(path.with_suffix(".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        return _record(cell, ref, path)


def _record(cell, ref, path):
    rows = json.loads(path.read_text()) if path.exists() else []
    key = (cell["robot"], cell["fault"], cell["transport"])
    rows = [r for r in rows if (r["robot"], r["fault"], r["transport"]) != key]
    ratio = (cell["figure"] / ref["figure"]) if cell["figure"] is not None and ref.get("figure") else None
    rows.append({"robot": cell["robot"], "fault": cell["fault"], "transport": cell["transport"],
                 "clock": cell["clock"], "sim_args": cell["sim_args"], "expect": cell["expect"],
                 "outcome": cell["outcome"], "figure": cell["figure"], "figure_name": cell["figure_name"],
                 "clean_figure": ref.get("figure"), "ratio_to_clean": ratio,
                 "ticks_to_fault": cell["ticks_to_fault"], "fw_rc": cell["fw_rc"], "sim_rc": cell["sim_rc"],
                 "states_rejected": (cell["status"] or {}).get("states_rejected"),
                 "bridged_ticks": (cell["status"] or {}).get("bridged_ticks"),
                 "torque_clamps": (cell["status"] or {}).get("torque_clamps"),
                 "injected": {k: v for k, v in cell["counts"].items() if k.startswith("injected_") and v},
                 "sim_overruns": cell["sim_overruns"], "gaps": cell["gaps"], "messages": cell["messages"]})
    order = {r: i for i, r in enumerate(ROBOTS)}
    forder = {f: i for i, f in enumerate(["clean", *FAULTS, "bus_off"])}
    rows.sort(key=lambda r: (r["transport"], order.get(r["robot"], 9), forder.get(r["fault"], 99)))
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(analyze_run.json_safe(rows), indent=1) + "\n")
    tmp.replace(path)
    return rows
