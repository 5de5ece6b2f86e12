"""The Section 4 scenario over real LCM in
lockstep, firmware and simulator as separate processes, at the 1 kHz-feasible
gain; figures computed from the lcm-logger file by the analysis tool."""
import pytest

import analyze_run
import scenario

# The paper's printed errors at t = 2 s (Fig. 4.5, PI-sat).
PAPER_PI_SAT_E_AT_2S = [9.8e-5, 2.9e-4]


@pytest.fixture(scope="module")
def runs(build, tmp_path_factory):
    d = tmp_path_factory.mktemp("arm2")
    out = {}
    for key, kind in (("sgn", "smc_sgn"), ("sat", "smc_sat"), ("pi_sat", "smc_pi_sat")):
        res = scenario.run_arm2_paper(d / f"{key}.lcmlog", kind, "feasible", build=build)
        assert res["sim_rc"] == 0, res["sim_stderr"]
        assert res["fw_rc"] == 0, res["fw_stderr"]
        out[key] = analyze_run.analyze_log(res["log"])
    return out


def test_runs_are_complete_and_fault_free(runs):
    for key, r in runs.items():
        assert r["final_state"] == "running", (key, r["fault_reason"])
        assert r["gain_mode"] == 1
        # The run itself is complete: the firmware answered every state.
        assert r["controller_status"]["commands_sent"] == 4001, key
        # lcm-logger 1.3.1 keeps LCM's default 30-message subscription queue
        # and can drop a few messages when the CPUs are contended; the analysis
        # reports such gaps. Allow at most 1% here.
        assert r["num_states"] >= 3960, (key, r["gaps"]["ARM_TRUTH"])
        assert r["q_source"] == "ARM_TRUTH"
        assert r["controller_status"]["torque_clamps"] == 0, key


def test_pi_sat_error_at_2s_within_10x_of_the_paper(runs):
    e = runs["pi_sat"]["e_at_2s"]
    for i in range(2):
        assert abs(e[i]) <= 10 * PAPER_PI_SAT_E_AT_2S[i], (i, e)


def test_sat_error_larger_than_pi_sat(runs):
    assert max(runs["sat"]["max_abs_e_after_0_5s"]) > max(runs["pi_sat"]["max_abs_e_after_0_5s"])
    for i in range(2):
        assert runs["sat"]["max_abs_e_after_0_5s"][i] > runs["pi_sat"]["max_abs_e_after_0_5s"][i]


def test_hf_power_separates_sgn_from_the_smooth_laws(runs):
    for i in range(2):
        sgn = runs["sgn"]["hf_power_ratio"][i]
        for smooth in ("sat", "pi_sat"):
            assert sgn >= 10 * runs[smooth]["hf_power_ratio"][i], (i, smooth, sgn, runs[smooth]["hf_power_ratio"])


def test_summary_has_the_documented_shape(runs):
    s = analyze_run.summarize_arm2(list(runs.values()))
    for key in ("sgn", "sat", "pi_sat"):
        for fig in ("e_at_2s", "max_abs_e_after_0_5s", "rms_e", "hf_power_ratio", "du_sign_changes_per_s"):
            assert len(s[key][fig]) == 2, (key, fig)


def test_realtime_mode_reports_its_timing_on_the_status_channel(build, tmp_path):
    """(The 10 s figure is `make bench`.) Both programs tick on
    their own 1 kHz clocks; the status channel carries the period error
    distribution and overruns, and the run summary repeats them. Wall-clock
    figures are checked for consistency only, never for speed."""
    res = scenario.run_arm2_paper(tmp_path / "rt.lcmlog", "smc_pi_sat", "feasible", build=build,
                                  clock="realtime", duration_s=2.0)
    assert res["fw_rc"] == 0 and res["sim_rc"] == 0, res["fw_stderr"] + res["sim_stderr"]
    assert "delay 1 tick(s): K = 250.0" in res["fw_stderr"]
    r = analyze_run.analyze_log(res["log"])
    st, tm = r["controller_status"], r["timing"]
    assert st["clock_mode"] == "realtime"
    # 2 s of 1 kHz ticks, less those a loaded machine made it skip, which
    # are then counted as overruns (a tick that overran skips to the next deadline)
    assert st["ticks"] <= 2001 and (st["ticks"] >= 1900 or tm["overruns"] > 0), (st["ticks"], tm["overruns"])
    assert 0 <= tm["period_err_p50_us"] <= tm["period_err_p99_us"] <= tm["period_err_p999_us"] <= tm["period_err_max_us"] + 1
    assert tm["period_err_max_us"] > 0
    assert tm["overruns"] >= 0 and 0 < tm["link_quality"] <= 1
    assert 0 < tm["compute_p50_us"] <= tm["compute_max_us"] + 1
    assert r["final_state"] == "running"


def test_a_run_with_dropped_states_ends_on_the_plant_time_without_a_fault(build, runs, tmp_path):
    """30 % of the states dropped (the first one may be among them): the
    firmware stops on the state that carries the plant's end time, not after
    counting --duration seconds of received states, so no lockstep watchdog
    tick and no stale_state at the end (measured: max |e| 1.5 x the clean run)."""
    res = scenario.run_arm2_paper(tmp_path / "drop.lcmlog", "smc_pi_sat", "feasible", build=build,
                                  sim_extra=["--inject-drop", "0.3"])
    assert res["sim_rc"] == 0 and res["fw_rc"] == 0, res["fw_stderr"] + res["sim_stderr"]
    r = analyze_run.analyze_log(res["log"])
    st = r["controller_status"]
    assert r["final_state"] == "running" and r["fault_reason"] == "", r["fault_reason"]
    assert r["safe_mode_commands"] == 0
    # every tick answered a state received: none waited out the lockstep timeout
    assert st["ticks"] == st["states_received"] == st["commands_sent"] < 0.8 * 4001, st
    clean = runs["pi_sat"]["max_abs_e_after_0_5s"]
    for i in range(2):
        assert r["max_abs_e_after_0_5s"][i] <= 3 * clean[i], (i, r["max_abs_e_after_0_5s"], clean)
