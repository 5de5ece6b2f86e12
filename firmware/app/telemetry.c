/* What rcs-fw tells: CTRL_STATUS and CTRL_CONFIG on LCM (every transport),
 * the configuration summary and the run's summary on stderr, and the
 * --timing-out JSON. */
#include "fw_app.h"

#include <errno.h>
#include <string.h>

#include "lcm_port.h"

/* The summary on stderr: what the configuration and the gain design found. */
void fw_app_print_setup(const fw_app *a)
{
    const fw_options *o = &a->s.opt;
    const fw_ctrl_config *c = &a->s.cfg;
    const fw_traj *tr = a->s.exc;
    if (tr)
        fprintf(stderr, "rcs-fw: %s excitation %s: %d series x %d harmonics, period %g s, %d cycle(s), run %g s\n",
                a->s.exc_is_tension ? "tension" : "joint", o->excitation, tr->n, tr->fourier.harmonics,
                2.0 * 3.14159265358979323846 / tr->fourier.wf_rad_s, tr->fourier.cycles, o->duration_s);
    if (c->kind == FW_CTRL_TENDON) {
        const fw_tendon_params *t = &c->tendon;
        fprintf(stderr, "rcs-fw: %s %s of %s%d, kp %.1f kd %.1f ki %.1f, tensions in [%g, %g] N, "
                "fault after %d saturated ticks or |e| > %g deg\n", a->s.model.name, o->controller,
                t->output == FW_TENDON_GAMMA ? "gamma" : "alpha", t->output == FW_TENDON_GAMMA ? 0 : t->output + 1,
                t->kp, t->kd, t->ki, t->f_min_n, t->f_max_n, t->pin_limit_ticks, o->e_max_deg);
        return;
    }
    const fw_smc_params *p = &c->smc;
    const fw_smc_bound *b = &a->s.bound;
    if (c->kind == FW_CTRL_CTC) {
        fprintf(stderr, "rcs-fw: %s ctc, kp %.1f kd %.1f (joint 1), %s trajectory over %g s\n", a->s.model.name,
                c->ctc.kp[0], c->ctc.kd[0], c->traj.shape == FW_TRAJ_QUINTIC ? "quintic" : c->traj.shape == FW_TRAJ_FOURIER ? "fourier" : "cubic",
                c->traj.tf_s);
        return;
    }
    const double K = p->K[0], margin = a->s.sampled_margin, limit = a->s.sampled_limit;
    fprintf(stderr, "rcs-fw: %s %s, K bound (13) = %.1f rad/s^2 (beta %.3f, da_max %.2f, |u_eq| %.2f, D %.3f)\n",
            a->s.model.name, o->controller, b->K_bound, b->beta_max, b->delta_a_max, b->u_eq_max, b->D_max);
    fprintf(stderr, "rcs-fw: sampled-data check at Ts = %g s, delay %d tick(s): K = %.1f gives Ts K lambda_max / Phi "
            "= %.3f, limit %.3f (%s; lambda_max(H^-1 H^) = %.3f, stable below K = %.1f)\n", p->Ts_s, a->s.delay_ticks, K,
            margin, limit, margin < limit ? "stable" : "UNSTABLE: the boundary layer will chatter", b->lambda_max,
            limit * a->s.phi_min / (p->Ts_s * b->lambda_max));
}

void fw_app_publish_status(fw_app *a)
{
    fw_status_extra x = {
        .robot = a->s.model.name, .controller = a->s.opt.controller, .clock_mode = a->s.opt.clock,
        .wall_us = fw_app_now_ns() / 1000, .overruns = a->overruns,
        .period_p50_us = fw_hist_quantile(&a->period_hist, 0.5),
        .period_p99_us = fw_hist_quantile(&a->period_hist, 0.99),
        .period_p999_us = fw_hist_quantile(&a->period_hist, 0.999),
        .period_max_us = a->period_hist.max_us,
        .compute_p50_us = fw_hist_quantile(&a->compute_hist, 0.5),
        .compute_p99_us = fw_hist_quantile(&a->compute_hist, 0.99),
        .compute_p999_us = fw_hist_quantile(&a->compute_hist, 0.999),
        .compute_max_us = a->compute_hist.max_us,
    };
    fw_lcm_publish_status(&a->s.data, &a->port, &x);
}

void fw_app_publish_config(const fw_app *a)
{
    fw_lcm_publish_config(a->s.model.name, a->s.opt.controller, a->s.pcount, a->s.pnames, a->s.pvalues, a->s.data.last.t_s);
}

static void hist_json(FILE *f, const char *name, const fw_hist *h)
{
    fprintf(f, "  \"%s\": {\"count\": %llu, \"p50\": %.3f, \"p99\": %.3f, \"p999\": %.3f, \"max\": %.3f, "
            "\"bin_us\": 1, \"bins\": [", name, (unsigned long long)h->count, fw_hist_quantile(h, 0.5),
            fw_hist_quantile(h, 0.99), fw_hist_quantile(h, 0.999), h->max_us);
    int first = 1;
    for (int b = 0; b <= FW_HIST_BINS; ++b) {
        if (!h->bin[b]) continue;
        fprintf(f, "%s[%d, %u]", first ? "" : ", ", b, (unsigned)h->bin[b]);
        first = 0;
    }
    fprintf(f, "]}");
}

/* --timing-out: what make soak reports, written once at exit. */
void fw_app_write_timing(const fw_app *a, const char *rt_report)
{
    FILE *f = fopen(a->s.opt.timing_out, "w");
    if (!f) { fprintf(stderr, "rcs-fw: cannot write %s: %s\n", a->s.opt.timing_out, strerror(errno)); return; }
    fprintf(f, "{\n  \"robot\": \"%s\", \"controller\": \"%s\", \"clock\": \"%s\", \"period_us\": %d,\n",
            a->s.model.name, a->s.opt.controller, a->s.opt.clock, a->s.opt.period_us);
    fprintf(f, "  \"rt\": \"%s\",\n  \"state\": \"%s\", \"fault_reason\": \"%s\", \"fault_tick\": %lld, "
            "\"overrun_budget\": %d,\n", rt_report, fw_run_state_name(a->s.data.state), fw_fault_name(a->s.data.fault),
            a->s.data.state == FW_RUN_FAULT ? (long long)a->s.data.fault_tick : 0LL, a->s.cfg.overrun_budget);
    fprintf(f, "  \"ticks\": %lld, \"fresh_ticks\": %lld, \"bridged_ticks\": %lld, \"overruns\": %lld, "
            "\"link_quality_last_window\": %.6f, \"link_quality_run\": %.6f,\n",
            (long long)a->s.data.ticks, (long long)a->s.data.fresh_ticks, (long long)a->s.data.bridged_ticks,
            (long long)a->overruns, fw_ctrl_link_quality(&a->s.data),
            a->s.data.ticks ? (double)a->s.data.fresh_ticks / (double)a->s.data.ticks : 1.0);
    fprintf(f, "  \"states_received\": %lld, \"commands_sent\": %lld, \"torque_clamps\": %lld, "
            "\"torque_rate_clamps\": %lld,\n", (long long)a->port.c.states_received, (long long)a->port.c.commands_sent,
            (long long)a->s.data.torque_clamps, (long long)a->s.data.torque_rate_clamps);
    hist_json(f, "period_err_us", &a->period_hist);
    fprintf(f, ",\n");
    hist_json(f, "compute_us", &a->compute_hist);
    fprintf(f, "\n}\n");
    fclose(f);
}

/* The run's summary line (and the CAN refusals) at exit. */
void fw_app_print_summary(const fw_app *a)
{
    if (!a->s.opt.quiet)
        fprintf(stderr, "rcs-fw: %s after %lld ticks (%lld fresh, %lld bridged), states %lld ok / %lld malformed / "
                "%lld rejected, %lld torque clamps, %lld torque rate clamps, period error p50 %.1f p99 %.1f p99.9 %.1f "
                "max %.1f us, compute p50 %.1f p99 %.1f p99.9 %.1f max %.1f us, overruns %lld, resets %lld accepted / "
                "%lld refused%s%s\n",
                fw_run_state_name(a->s.data.state), (long long)a->s.data.ticks, (long long)a->s.data.fresh_ticks,
                (long long)a->s.data.bridged_ticks, (long long)a->port.c.states_received,
                (long long)a->port.c.states_malformed, (long long)a->port.c.states_rejected,
                (long long)a->s.data.torque_clamps, (long long)a->s.data.torque_rate_clamps,
                fw_hist_quantile(&a->period_hist, 0.5), fw_hist_quantile(&a->period_hist, 0.99),
                fw_hist_quantile(&a->period_hist, 0.999), a->period_hist.max_us,
                fw_hist_quantile(&a->compute_hist, 0.5), fw_hist_quantile(&a->compute_hist, 0.99),
                fw_hist_quantile(&a->compute_hist, 0.999), a->compute_hist.max_us, (long long)a->overruns,
                (long long)a->s.data.resets_accepted, (long long)a->s.data.resets_refused,
                a->s.data.state == FW_RUN_FAULT ? ", fault " : "", fw_fault_name(a->s.data.fault));
    if (!a->s.opt.quiet && a->over_can)
        fprintf(stderr, "rcs-fw: CAN frames refused: %lld bad ID, %lld bad DLC, %lld bad range, %lld repeated, "
                "%lld stale, %lld other; %lld lost in the kernel, %lld incomplete sets\n",
                (long long)a->port.c.frames_bad_id, (long long)a->port.c.frames_bad_dlc,
                (long long)a->port.c.frames_bad_range, (long long)a->port.c.frames_repeated,
                (long long)a->port.c.frames_stale, (long long)a->port.c.frames_other,
                (long long)a->port.c.frames_lost_kernel, (long long)a->port.c.sets_dropped);
}
