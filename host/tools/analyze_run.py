#!/usr/bin/python3
"""Analyse the LCM log of a run of the stack: tracking errors, chattering, timing.

Everything is taken from the logged messages (robot, controller, gains, plant),
so the tool works on the log of any run. Each message is decoded with the
generated class whose fingerprint matches its first 8 bytes; the samples are
aligned on the plant tick (state seq): e(k) = q_d(k) - q(k) with the setpoint
and command that answered state k, q from ARM_TRUTH if logged, else ARM_STATE.

    /usr/bin/python3 host/tools/analyze_run.py out/arm2/*.lcmlog --json runs.json --plots plots/

Importable: analyze_log(path) -> run dict, summarize_arm2(runs) -> summary dict.
Exit code 2 with a one-line error on bad input (missing, corrupt or truncated
log, no state messages, missing bindings).
"""
import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

# The one LCM log reader, shared with the rcs package (rcs.log); run_log.py
# decodes the log on top of it.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "python" / "rcs"))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from lcmlog import LogError  # noqa: E402
from run_log import (DEFAULT_GEN, AnalysisError, decode_error_text,  # noqa: E402,F401 (load_bindings: for importers)
                     load_bindings, read_log)

GAIN_MODES = {0: "paper_eq13", 1: "feasible_1khz", 2: "user"}
T_SETTLED_S = 0.5      # start of the window of the "after transient" figures
T_PROBE_S = 2.0        # the paper prints e1, e2 at t = 2 s
HF_CUTOFF_HZ = 50.0    # chattering band: well above the trajectory's content
TIMING_FIELDS = ("overruns", "period_err_p50_us", "period_err_p99_us", "period_err_p999_us",
                 "period_err_max_us", "compute_p50_us", "compute_p99_us", "compute_max_us",
                 "link_quality")
FIGURES = ("e_at_2s", "max_abs_e_after_0_5s", "rms_e", "hf_power_ratio", "du_sign_changes_per_s")
KIND_KEYS = {"smc_sgn": "sgn", "smc_sat": "sat", "smc_pi_sat": "pi_sat"}


def _finite_rows(t, x):
    ok = np.isfinite(t) & np.isfinite(x)
    return t[ok], x[ok]


def _power_spectrum(t, x):
    """(f, one-sided power of x: linear fit removed, Hann window), or None."""
    t, x = _finite_rows(np.asarray(t, float), np.asarray(x, float))
    n = len(x)
    if n < 8:
        return None
    dt = float(np.median(np.diff(t)))
    if dt <= 0:
        return None
    tt = t - t[0]                      # conditioning of the fit
    x = x - np.polyval(np.polyfit(tt, x, 1), tt)
    p = np.abs(np.fft.rfft(x * np.hanning(n))) ** 2
    p[1:] *= 2                         # one-sided: fold the negative frequencies...
    if n % 2 == 0:
        p[-1] /= 2                     # ...except at Nyquist, which has no twin
    if not np.any(np.abs(x) > 1e-12 * max(1.0, float(np.max(np.abs(x))))):
        p[:] = 0.0
    return np.fft.rfftfreq(n, dt), p


def hf_power_ratio(t, x, cutoff_hz=HF_CUTOFF_HZ):
    """Share of the power above cutoff_hz in the one-sided spectrum of x
    (linear fit removed, Hann window, DC bin excluded). The samples are taken as
    uniform at the median period. 0.0 for a signal with no varying part."""
    fp = _power_spectrum(t, x)
    if fp is None:
        return None
    f, p = fp
    total = p[f > 0].sum()
    return float(p[f > cutoff_hz].sum() / total) if total > 0 else 0.0


def hf_power_ratio_all(t, u, cutoff_hz=HF_CUTOFF_HZ):
    """The same share for the control effort of all joints together (powers
    summed over joints), so joints with almost no torque do not dominate."""
    hf = total = 0.0
    for j in range(u.shape[1]):
        fp = _power_spectrum(t, u[:, j])
        if fp is None:
            return None
        f, p = fp
        hf += p[f > cutoff_hz].sum()
        total += p[f > 0].sum()
    return float(hf / total) if total > 0 else 0.0


# Steps of a command at most this large (N m, or N for tensions) count as held: far below any
# drive's resolution, far above the rounding noise a held command carries (1e-13 to 1e-9 N m on
# the Puma's wrist), which would otherwise count as chatter.
DU_FLOOR = 1e-6


def du_sign_changes_per_s(t, x):
    """Sign changes of the first difference of x per second (steps of at most DU_FLOOR ignored,
    so a held value neither breaks nor makes a change)."""
    t, x = _finite_rows(np.asarray(t, float), np.asarray(x, float))
    if len(x) < 3 or t[-1] <= t[0]:
        return None
    d = np.diff(x)
    s = np.where(np.abs(d) > DU_FLOOR, np.sign(d), 0.0)
    s = s[s != 0]
    return float(np.count_nonzero(s[1:] != s[:-1]) / (t[-1] - t[0]))


def _per_joint(fn, t, x):
    return [fn(t, x[:, j]) for j in range(x.shape[1])]


def _sample_at(t, x, t0, period):
    """Row of x (all joints finite) at the sample nearest t0, and its time;
    (None, None) if the finite samples do not reach t0 (within half a period)."""
    ok = np.all(np.isfinite(x), axis=1)
    if not ok.any():
        return None, None
    tt, xx = t[ok], x[ok]
    tol = 0.5 * period if period else 0.0
    if tt[-1] < t0 - tol or tt[0] > t0 + tol:
        return None, None
    i = int(np.argmin(np.abs(tt - t0)))
    return xx[i].tolist(), float(tt[i])


def _nan_stat(fn, x):
    """fn over the finite values of each column; None for an empty column."""
    out = []
    for j in range(x.shape[1]):
        c = x[:, j][np.isfinite(x[:, j])]
        out.append(float(fn(c)) if c.size else None)
    return out


def _index(messages, key):
    """{key: first message}, number of duplicates."""
    out, dups = {}, 0
    for m in messages:
        k = getattr(m, key)
        if k in out:
            dups += 1
        else:
            out[k] = m
    return out, dups


def _ranges(sorted_values, limit=20):
    """[[first, last], ...] of runs of consecutive integers (at most `limit`)."""
    out = []
    for v in sorted_values:
        if out and v == out[-1][1] + 1:
            out[-1][1] = v
        elif len(out) < limit:
            out.append([v, v])
        else:
            break
    return out


def _seq_gaps(present, dups):
    """Gaps of a stream keyed by plant tick: missing ticks inside its span."""
    if not present:
        return {"count": 0, "first": None, "last": None, "missing": 0, "duplicates": dups, "missing_ranges": []}
    lo, hi = min(present), max(present)
    missing = sorted(set(range(lo, hi + 1)) - set(present)) if hi - lo < 10_000_000 else []
    return {"count": len(present), "first": lo, "last": hi, "missing": (hi - lo + 1) - len(present),
            "duplicates": dups, "missing_ranges": _ranges(missing)}


def _answer_gaps(answers, dups, state_seqs):
    """Gaps of setpoints/commands against the states: states inside the answered
    span without an answer (a lead-in before the controller runs is normal)."""
    answered = [k for k in state_seqs if k in answers]
    g = {"count": len(answers), "duplicates": dups, "orphans": len(set(answers) - set(state_seqs)),
         "first": answered[0] if answered else None, "last": answered[-1] if answered else None}
    inside = [k for k in state_seqs if answered and g["first"] <= k <= g["last"] and k not in answers]
    g.update(missing=len(inside), missing_ranges=_ranges(inside),
             unanswered_before=sum(1 for k in state_seqs if answered and k < g["first"]))
    return g


def _slots(msg):
    if msg is None:
        return None
    return {s: (list(v) if isinstance(v, (tuple, list)) else v) for s, v in
            ((s, getattr(msg, s)) for s in msg.__slots__)}


def _params(msg):
    return dict(zip(msg.names, (float(v) for v in msg.values))) if msg is not None else {}


# ---------------------------------------------------------------- analysis

def _layer_ratio(seqs, t, setpoints, params, nj, settle_s):
    """SMC: max over t >= settle_s and the joints of |S_j| / Phi_j (<= 1: the
    run stays inside the sliding layer); None for a law without a layer."""
    phi = [params.get(f"Phi_{j + 1}") for j in range(nj)]
    if not all(p and p > 0 for p in phi):
        return None
    none = [math.nan] * nj
    s = np.array([setpoints[k].s[:nj] if k in setpoints else none for k, tk in zip(seqs, t) if tk >= settle_s],
                 float).reshape(-1, nj)
    s = np.abs(s) / np.array(phi, float)
    return float(np.nanmax(s)) if s.size and not np.all(np.isnan(s)) else None


def analyze_log(path, gen_dir=None, *, strict=True, progress=None, keep_series=False, settle_s=None):
    """Figures and facts of one run log as a JSON-able dict (after json_safe):
    per-joint lists for the figures, None where a figure cannot be computed.
    Raises LogError or AnalysisError on bad input. keep_series adds
    "series": {"t", "e", "u"} numpy arrays (for plots; json_safe drops it).
    settle_s: start of the window of the chattering figures (default 0.5 s,
    the 2-link issue's; the Puma's is 0.2 s)."""
    msgs, info = read_log(path, gen_dir, strict, progress)
    warn = []
    for ch, err in info["decode_errors"].items():
        warn.append("decode errors on " + decode_error_text(ch, err))
    q_source = "ARM_TRUTH" if msgs["ARM_TRUTH"] else "ARM_STATE"
    if not msgs[q_source]:
        bad = [decode_error_text(ch, info["decode_errors"][ch]) for ch in ("ARM_STATE", "ARM_TRUTH")
               if ch in info["decode_errors"]]
        raise AnalysisError(f"{path}: no decodable state messages on ARM_STATE/ARM_TRUTH"
                            + (f" ({'; '.join(bad)})" if bad else f" ({info['events']} events, channels: "
                               f"{', '.join(sorted(info['channels'])) or 'none'})"))
    if info["truncated"]:
        warn.append(f"truncated log, analysed up to {info['truncated']}")
    if info["event_number_gaps"]:
        warn.append(f"{len(info['event_number_gaps'])} event-number gaps in the log (events missing), "
                    f"first {info['event_number_gaps'][0]}")

    states, state_dups = _index(msgs[q_source], "seq")
    seqs = sorted(states)
    nj = states[seqs[0]].num_joints
    if not 1 <= nj <= len(states[seqs[0]].q_rad):
        raise AnalysisError(f"{path}: state num_joints = {nj} is out of range")
    setpoints, sp_dups = _index(msgs["ARM_SETPOINT"], "state_seq")
    commands, cmd_dups = _index(msgs["ARM_COMMAND"], "state_seq")
    nan = [math.nan] * nj
    t = np.array([states[k].t_us for k in seqs], float) * 1e-6
    q = np.array([states[k].q_rad[:nj] for k in seqs], float)
    q_d = np.array([setpoints[k].q_rad[:nj] if k in setpoints else nan for k in seqs], float)
    u = np.array([commands[k].tau_nm[:nj] if k in commands else nan for k in seqs], float)
    e = q_d - q
    gaps = {q_source: _seq_gaps(seqs, state_dups),
            "ARM_SETPOINT": _answer_gaps(setpoints, sp_dups, seqs),
            "ARM_COMMAND": _answer_gaps(commands, cmd_dups, seqs)}
    if q_source == "ARM_TRUTH" and msgs["ARM_STATE"]:
        sensed, sensed_dups = _index(msgs["ARM_STATE"], "seq")
        gaps["ARM_STATE"] = _seq_gaps(sorted(sensed), sensed_dups)
    for ch, g in gaps.items():
        if g["missing"] or g["duplicates"]:
            warn.append(f"{ch}: {g['missing']} missing, {g['duplicates']} duplicate ticks"
                        + (f", first missing {g['missing_ranges'][0]}" if g["missing_ranges"] else ""))
    for ch in ("ARM_SETPOINT", "ARM_COMMAND"):
        if not msgs[ch]:
            warn.append(f"no {ch} messages: figures that need them are null")

    period = float(np.median(np.diff(t))) if len(t) > 1 else None
    settle_s = T_SETTLED_S if settle_s is None else settle_s
    late = t >= settle_s
    e_2s, t_2s = _sample_at(t, e, T_PROBE_S, period)

    configs = [m for m in msgs["CTRL_CONFIG"] if m.source == "firmware"] or msgs["CTRL_CONFIG"]
    config = configs[-1] if configs else None
    if len({(tuple(m.names), tuple(m.values)) for m in configs}) > 1:
        warn.append("controller configuration changed during the run; the last one is reported")
    plant = msgs["PLANT_CONFIG"][-1] if msgs["PLANT_CONFIG"] else None
    status = msgs["CTRL_STATUS"][-1] if msgs["CTRL_STATUS"] else None
    sim = msgs["SIM_STATUS"][-1] if msgs["SIM_STATUS"] else None
    params = _params(config)
    gain_mode = int(params["gain_mode"]) if "gain_mode" in params else None
    if status is not None and status.state_name == "fault":
        warn.append(f"controller ended in fault: {status.fault_reason or '(no reason given)'}")

    run = {
        "log": str(path),
        "robot": (config and config.robot) or (status and status.robot) or (plant and plant.robot) or None,
        "controller": (config and config.kind) or (status and status.controller) or None,
        "K": params.get("K_1"),
        "K_joints": [params.get(f"K_{j + 1}") for j in range(nj)],
        "gain_mode": gain_mode,
        "gain_mode_name": GAIN_MODES.get(gain_mode),
        "params": params,
        "plant": _params(plant),
        "q_source": q_source,
        "num_joints": nj,
        "num_states": len(seqs),
        "t_start_s": float(t[0]),
        "duration_s": float(t[-1] - t[0]),
        "period_s": period,
        "gaps": gaps,
        "e_at_2s": e_2s,
        "t_e_at_2s": t_2s,
        "settle_s": settle_s,
        "max_abs_e_after_0_5s": _nan_stat(lambda c: np.max(np.abs(c)), e[t >= 0.5]),
        "max_abs_e_after_0_2s": _nan_stat(lambda c: np.max(np.abs(c)), e[t >= 0.2]),
        "rms_e": _nan_stat(lambda c: np.sqrt(np.mean(c ** 2)), e),
        "hf_power_ratio": _per_joint(hf_power_ratio, t[late], u[late]),
        "hf_power_ratio_all_joints": hf_power_ratio_all(t[late], u[late]) if len(t[late]) else None,
        "du_sign_changes_per_s": _per_joint(du_sign_changes_per_s, t[late], u[late]),
        "max_abs_u": _nan_stat(lambda c: np.max(np.abs(c)), u),
        "max_abs_s_over_phi": _layer_ratio(seqs, t, setpoints, params, nj, settle_s),
        "safe_mode_commands": sum(1 for c in msgs["ARM_COMMAND"] if c.mode != 0),   # fault reaction
        "final_state": status.state_name if status else None,
        "fault_reason": status.fault_reason if status else None,
        "timing": {f: getattr(status, f) for f in TIMING_FIELDS} if status else None,
        "controller_status": _slots(status),
        "sim_status": _slots(sim),
        "log_info": info,
        "warnings": warn,
    }
    if keep_series:
        run["series"] = {"t": t, "e": e, "u": u}
    return run


def analyze_tendon_log(path, gen_dir=None, *, keep_series=False):
    """Figures of a tendon-robot run (controller tendon_ctc): the controlled
    output's error, the tensions, the outcome, and for a diverging run when the
    tensions first pinned at a limit, when the firmware faulted and the largest
    |alpha_1| before it."""
    msgs, info = read_log(path, gen_dir, True, None)
    truth = {m.seq: m for m in msgs["ARM_TRUTH"] or msgs["ARM_STATE"]}
    sps = {m.state_seq: m for m in msgs["TENDON_SETPOINT"]}
    cmds = {}
    for c in msgs["TENDON_COMMAND"]:
        cmds.setdefault(c.state_seq, c)
    if not truth or not cmds:
        raise AnalysisError(f"{path}: no tendon-robot run (ARM_TRUTH and TENDON_COMMAND needed)")
    seqs = sorted(truth)
    t = np.array([truth[k].t_us for k in seqs], float) * 1e-6
    n = truth[seqs[0]].num_joints
    alpha = np.array([truth[k].q_rad[:n] for k in seqs], float)
    e = np.array([sps[k].q_d_rad - sps[k].q_rad if k in sps else np.nan for k in seqs], float)
    f = np.array([cmds[k].tension_n[:2] if k in cmds else [np.nan, np.nan] for k in seqs], float)
    safe = np.array([k in cmds and cmds[k].mode == 1 for k in seqs])
    sat = np.array([k in sps and sps[k].saturated == 1 for k in seqs])
    status = msgs["CTRL_STATUS"][-1] if msgs["CTRL_STATUS"] else None
    config = msgs["CTRL_CONFIG"][-1] if msgs["CTRL_CONFIG"] else None
    params = _params(config)
    out = int(params.get("output", 1))
    fault = status is not None and status.state_name == "fault"
    t_fault = float(t[np.argmax(safe)]) if safe.any() else None
    t_pin = float(t[np.argmax(sat)]) if sat.any() else None
    before = t <= t_fault if t_fault is not None else np.ones_like(t, bool)
    run = {
        "log": str(path),
        "robot": config.robot if config else None,
        "controller": config.kind if config else None,
        "output": "gamma" if out < 0 else f"alpha_{out + 1}",
        "num_joints": n,
        "duration_s": float(t[-1] - t[0]),
        "max_abs_e_deg": float(np.degrees(np.nanmax(np.abs(e[~safe])))) if (~safe).any() else None,
        "min_tension_n": float(np.nanmin(f)),
        "max_tension_n": float(np.nanmax(f)),
        "outcome": f"fault:{status.fault_reason}" if fault else ("tracking" if status else "unknown"),
        "t_first_pin_s": t_pin,
        "t_fault_s": t_fault,
        "max_abs_alpha1_before_fault_deg": float(np.degrees(np.max(np.abs(alpha[before, 0])))),
        "final_alpha_deg": np.degrees(alpha[-1]).tolist(),
        "controller_status": _slots(status),
        "params": params,
        "log_info": info,
    }
    if keep_series:
        run["series"] = {"t": t, "alpha": alpha, "e": e, "f": f}
    return run


def summarize_puma560(runs):
    """The object of out/puma560/summary.json: smc_pi (kind smc_pi_sat) and ctc."""
    keys = {"smc_pi_sat": "smc_pi", "ctc": "ctc"}
    summary = {}
    for r in runs:
        key = keys.get(r.get("controller"))
        if key is None or not str(r.get("robot", "")).startswith("puma560"):
            continue
        if key in summary:
            raise ValueError(f"two {r['controller']} runs: {summary[key]['log']} and {r['log']}")
        summary[key] = {"max_abs_e_after_0_2s": r["max_abs_e_after_0_2s"], "rms_e": r["rms_e"],
                        "hf_power_ratio": r["hf_power_ratio"],
                        "hf_power_ratio_all_joints": r["hf_power_ratio_all_joints"], "max_abs_u": r["max_abs_u"],
                        "hf_window_start_s": r["settle_s"], "log": r["log"]}
    return summary


def summarize_arm2(runs):
    """The object of out/arm2/summary.json: figures of the 1 kHz-feasible runs
    (gain_mode 1) under sgn/sat/pi_sat, and of the paper-gain runs (gain_mode 0)
    under paper_gain. Two runs for one slot are an error (which one is meant?)."""
    summary = {"paper_gain": {}}
    for r in runs:
        key = KIND_KEYS.get(r.get("controller"))
        if key is None or r.get("robot") not in ("arm2", None) or r.get("gain_mode") not in (0, 1):
            continue
        slot = summary if r["gain_mode"] == 1 else summary["paper_gain"]
        if key in slot:
            raise ValueError(f"two {r['controller']} runs with gain_mode {r['gain_mode']}: "
                             f"{slot[key]['log']} and {r['log']}")
        slot[key] = {**{f: r[f] for f in FIGURES}, "K": r["K"], "log": r["log"]}
    return summary


# ---------------------------------------------------------------- output

def json_safe(x):
    """NaN/inf -> null, numpy scalars and arrays -> Python (JSON has no NaN)."""
    if isinstance(x, dict):
        return {str(k): json_safe(v) for k, v in x.items() if k != "series"}
    if isinstance(x, (list, tuple, np.ndarray)):
        return [json_safe(v) for v in x]
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    return x


def _fmt(v, spec=".2e"):
    if v is None:
        return "-"
    if isinstance(v, list):
        return " ".join(_fmt(x, spec) for x in v)
    return format(v, spec)


def format_table(runs):
    head = ["log", "controller", "K", "e@2s [rad]", "max|e| t>=0.5s [rad]", "RMS e [rad]",
            "hf ratio >50Hz", "du sign ch./s"]
    rows = [[Path(r["log"]).name, r["controller"] or "-", _fmt(r["K"], ".4g"), _fmt(r["e_at_2s"]),
             _fmt(r["max_abs_e_after_0_5s"]), _fmt(r["rms_e"]), _fmt(r["hf_power_ratio"], ".3f"),
             _fmt(r["du_sign_changes_per_s"], ".0f")] for r in runs]
    widths = [max(len(x) for x in col) for col in zip(head, *rows)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip() for row in [head] + rows]
    for r in runs:
        if r["final_state"] not in (None, "running"):
            lines.append(f"note: {Path(r['log']).name}: controller ended in state {r['final_state']}"
                         + (f" ({r['fault_reason']})" if r["fault_reason"] else ""))
    return "\n".join(lines)


def _label(r):
    if r["controller"] == "ctc":
        p = r["params"]
        return f"ctc, kp = {p.get('kp_1', float('nan')):.4g}, kd = {p.get('kd_1', float('nan')):.4g}"
    k = f", K = {r['K']:.4g}" if r["K"] is not None else ""
    mode = f" ({r['gain_mode_name']})" if r["gain_mode_name"] else ""
    return f"{r['controller'] or 'unknown controller'}{k}{mode}"


def write_plots(runs, out_dir):
    """Per run a PNG like the paper's Figs. 4.3-4.5 (errors on top, inputs below,
    one column per joint); with several runs one comparison PNG of the errors."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written, used = [], set()
    for r in runs:
        s, nj = r["series"], r["num_joints"]
        # up to 3 joints a row: errors in the first block of rows, inputs below
        cols = min(nj, 3)
        blocks = -(-nj // cols)
        fig, ax = plt.subplots(2 * blocks, cols, figsize=(5 * cols, 3 * 2 * blocks), sharex=True, squeeze=False)
        for j in range(nj):
            re, c = j // cols, j % cols
            ax[re, c].plot(s["t"], s["e"][:, j], lw=0.8)
            ax[re, c].set_ylabel(f"e{j + 1} [rad]")
            ax[blocks + re, c].plot(s["t"], s["u"][:, j], lw=0.6, color="tab:red")
            ax[blocks + re, c].set_ylabel(f"u{j + 1} [N m]")
            for a in (ax[re, c], ax[blocks + re, c]):
                a.grid(True, alpha=0.3)
        for c in range(cols):
            ax[-1, c].set_xlabel("t [s]")
        fig.suptitle(f"{r['robot'] or ''} {_label(r)}")
        fig.tight_layout()
        stem = Path(r["log"]).stem
        name = stem if stem not in used else f"{stem}_{len(used)}"
        used.add(name)
        written.append(out_dir / f"{name}.png")
        fig.savefig(written[-1], dpi=110)
        plt.close(fig)
    if len(runs) > 1:
        nj = max(r["num_joints"] for r in runs)
        cols = min(nj, 3)
        rows = -(-nj // cols)
        fig, ax = plt.subplots(rows, cols, figsize=(6 * cols, 4.5 * rows), squeeze=False)
        for r in runs:
            for j in range(r["num_joints"]):
                ax[j // cols, j % cols].plot(r["series"]["t"], r["series"]["e"][:, j], lw=0.8,
                                             label=f"{Path(r['log']).stem}: {_label(r)}")
        for j in range(nj):
            a = ax[j // cols, j % cols]
            a.set(xlabel="t [s]", ylabel=f"e{j + 1} [rad]")
            a.grid(True, alpha=0.3)
            a.legend(fontsize=7)
        fig.suptitle("tracking errors")
        fig.tight_layout()
        written.append(out_dir / "compare_errors.png")
        fig.savefig(written[-1], dpi=110)
        plt.close(fig)
    return written


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 epilog="Exit code 2 on bad input, with a one-line error on stderr.")
    ap.add_argument("logs", nargs="+", metavar="LOG", help="lcm-logger event log(s) of a run")
    ap.add_argument("--json", metavar="FILE", help='write {"runs": [per-run objects]} to FILE')
    ap.add_argument("--summary", metavar="FILE", help="write summarize_arm2() of the runs to FILE")
    ap.add_argument("--plots", metavar="DIR", help="write per-run PNGs (and a comparison PNG) to DIR")
    ap.add_argument("--gen", metavar="DIR", default=None,
                    help=f"generated Python LCM bindings (default {DEFAULT_GEN})")
    ap.add_argument("--allow-truncated", action="store_true",
                    help="analyse a log with a truncated last event up to it (warning) instead of failing")
    ap.add_argument("--quiet", action="store_true", help="no progress or warnings on stderr")
    args = ap.parse_args(argv)

    def note(msg):
        if not args.quiet:
            print(f"analyze_run: {msg}", file=sys.stderr)

    runs = []
    try:
        for path in args.logs:
            shown = [0]                                  # last decile reported

            def progress(offset, size, path=path, shown=shown):
                if size > 16 << 20 and offset * 10 // size > shown[0]:
                    shown[0] = offset * 10 // size
                    note(f"reading {path}: {shown[0] * 10}% of {size >> 20} MiB")
            run = analyze_log(path, args.gen, strict=not args.allow_truncated, progress=progress,
                              keep_series=bool(args.plots))
            for w in run["warnings"]:
                note(f"warning: {Path(path).name}: {w}")
            runs.append(run)
    except (LogError, AnalysisError) as e:
        print(f"analyze_run: error: {e}", file=sys.stderr)
        return 2
    try:
        summary = summarize_arm2(runs) if args.summary else None
    except ValueError as e:
        print(f"analyze_run: error: {e}", file=sys.stderr)
        return 2
    print(format_table(runs))
    try:
        if args.json:
            Path(args.json).parent.mkdir(parents=True, exist_ok=True)
            Path(args.json).write_text(json.dumps({"runs": json_safe(runs)}, indent=1) + "\n")
        if args.summary:
            Path(args.summary).parent.mkdir(parents=True, exist_ok=True)
            Path(args.summary).write_text(json.dumps(json_safe(summary), indent=1) + "\n")
        if args.plots:
            for p in write_plots(runs, args.plots):
                note(f"wrote {p}")
    except OSError as e:
        print(f"analyze_run: error: cannot write output: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
