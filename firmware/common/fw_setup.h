/* The controller configuration from the firmware's options (see rcs-fw
 * --help): one table of options for every platform, the configuration and the
 * gain design built from them, and the figures published on CTRL_CONFIG.
 * Platform-neutral: no file, clock or transport. */
#ifndef FW_SETUP_H
#define FW_SETUP_H

#include <stddef.h>

#include "fw_controller.h"
#include "fw_model.h"
#include "fw_smc.h"
#include "fw_traj.h"

enum { GAIN_PAPER = 0, GAIN_FEASIBLE = 1, GAIN_VALUE = 2 };

typedef struct {
    char robot[256];
    char controller[32];
    double alpha, C[FW_MAX_JOINTS], Phi[FW_MAX_JOINTS], KI[FW_MAX_JOINTS];
    int nC, nPhi, nKI;
    double kp[FW_MAX_JOINTS], kd[FW_MAX_JOINTS];
    int nkp, nkd;
    double ki_out;                   /* tendon_ctc: integral gain of eq. (7) */
    int output;                      /* tendon_ctc: FW_TENDON_GAMMA or joint index */
    double f_min_n, f_max_n, pin_ms, e_max_deg;
    double tensions[FW_MAX_JOINTS];  /* tendon_open_loop */
    int ntensions;
    char traj[16];
    char excitation[256];            /* --trajectory fourier: the .exc file */
    int cycles;                      /* periods of the excitation played */
    int duration_set;
    char from_pose[32], to_pose[32];
    int gain_mode;
    double K_value;
    double D_bound;
    int D_set;
    double from[FW_MAX_JOINTS], to[FW_MAX_JOINTS];
    int nfrom, nto, from_xy, to_xy, elbow_positive;
    double tf_s;
    char clock[16];
    double duration_s;
    int stale_ticks;
    int delay_ticks;                 /* -1: by clock (0 lockstep, 1 realtime) */
    double wait_state_s;
    double lockstep_timeout_s;
    int period_us;
    char lcm_url[256];
    char transport[8], iface[32], can_variant[8];
    int quiet;
    /* faults and limits (fw_limits.h) */
    int arm_ticks;
    double joint_margin_rad, velocity_margin, torque_limit_ms;
    double tau_rate[FW_MAX_JOINTS];
    int ntau_rate;                   /* 0: the default */
    int link_window_ticks;
    double link_quality_min;
    int overrun_budget;
    int frozen_ticks;
    double frozen_motion_rad;
    int safe_ramp_ticks;
    double safe_damping[FW_MAX_JOINTS];
    int nsafe_damping;               /* 0: the robot's default */
    /* real time */
    int rt, require_rt, rt_priority, cpu;
    double inject_compute_us;        /* test hook: busy time added to every tick */
    char timing_out[256];            /* --timing-out FILE: the histograms as JSON at exit */
} fw_options;

#define FW_SETUP_MAX_PARAMS 192

/* Reads an excitation file (--trajectory fourier) into tr; a platform without
 * files leaves the hook NULL and refuses the option. */
typedef int (*fw_excitation_loader)(const char *path, const fw_model *m, int cycles, fw_traj *tr, int *is_tension,
                                    char *err, size_t errlen);

typedef struct {
    fw_options opt;
    fw_model model;              /* filled by the caller (robot file) before fw_setup_build */
    fw_ctrl_config cfg;
    fw_ctrl_data data;
    fw_traj exc_tension;         /* tendon robot: the tension series (kind = tension) */
    fw_excitation_loader load_excitation;
    /* what the build found, for a summary */
    const fw_traj *exc;          /* the excitation played, or NULL */
    int exc_is_tension;
    fw_smc_bound bound;          /* SMC: the bound of eq. (13) */
    int delay_ticks;
    double K_feasible, sampled_margin, sampled_limit, phi_min;
    /* CTRL_CONFIG: name = value */
    int pcount;
    const char *pnames[FW_SETUP_MAX_PARAMS];
    double pvalues[FW_SETUP_MAX_PARAMS];
    char pname_store[FW_SETUP_MAX_PARAMS][32];
} fw_setup;

void fw_setup_defaults(fw_setup *s);
/* One option (key without "--", '-' or '_'); -1 with a one-line message. */
int fw_setup_option(fw_setup *s, const char *key, const char *val, char *err, size_t errlen);
/* The configuration from the options and s->model: s->cfg, s->data
 * initialised, the CTRL_CONFIG figures. -1 with a message. */
int fw_setup_build(fw_setup *s, char *err, size_t errlen);
/* Appends name (name_JOINT for joint > 0) = v to the CTRL_CONFIG figures. */
void fw_setup_param(fw_setup *s, const char *name, int joint, double v);

#endif
