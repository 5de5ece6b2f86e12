/* One controller tick, transport-free, in libfranka's order: take the state
 * (or bridge a missed one), check it, evaluate the setpoint, run the law,
 * saturate and check the command.
 *
 * State machine: INIT (no state yet) -> ARMED (fresh states arrive and every
 * check passes for arm_ticks consecutive fresh ticks; a miss restarts the
 * count) -> RUNNING -> FAULT (latched, named reason; the safe reaction of
 * fw_limits.h, FW_MODE_SAFE on every command) -> ARMED only by
 * fw_ctrl_reset() when the fault's condition is gone -> RUNNING after
 * arm_ticks. The trajectory's time origin is the first state: the armed
 * ticks track its start, at rest at the plant's pose (a hold; kept so that
 * the figures of every scenario are those measured before), and RUNNING
 * continues it. After a reset the command holds the pose measured at the
 * reset (q_d = q, qd_d = qdd_d = 0). Limits: fw_limits.h. */
#ifndef FW_CONTROLLER_H
#define FW_CONTROLLER_H

#include <stdint.h>

#include "fw_limits.h"
#include "fw_model.h"
#include "fw_smc.h"
#include "fw_tendon.h"
#include "fw_traj.h"
#include "fw_types.h"

typedef enum { FW_RUN_INIT = 0, FW_RUN_ARMED = 1, FW_RUN_RUNNING = 2, FW_RUN_FAULT = 3 } fw_run_state;

typedef enum {
    FW_FAULT_NONE = 0,
    FW_FAULT_STALE_STATE,        /* no fresh state for more than stale_limit_ticks */
    FW_FAULT_NONFINITE_STATE,    /* NaN or Inf in a received state */
    FW_FAULT_NONFINITE_COMMAND,  /* the law produced NaN or Inf */
    FW_FAULT_TENSION_LIMIT,      /* tendon tensions pinned at a limit too long: divergence */
    FW_FAULT_OUTPUT_ERROR,       /* controlled output too far from its setpoint */
    FW_FAULT_MODEL,              /* the model's inertia or J B degenerate */
    FW_FAULT_JOINT_LIMIT,        /* measured q outside [q_min - margin, q_max + margin] */
    FW_FAULT_VELOCITY_LIMIT,     /* measured |qd| > qd_max (1 + margin) */
    FW_FAULT_TORQUE_LIMIT,       /* the torque clamp acting on a joint too many ticks in a row */
    FW_FAULT_LINK_QUALITY,       /* share of fresh states over the window below the minimum */
    FW_FAULT_OVERRUN_BUDGET,     /* more overruns than the budget in the last FW_OVERRUN_WINDOW ticks */
    FW_FAULT_FROZEN_STATE,       /* q bit-identical while the measured qd says the joints moved */
    FW_FAULT_BUS_OFF,            /* the fieldbus controller reported bus-off (CAN): commands cannot reach the drives */
    FW_FAULT_COUNT
} fw_fault;

const char *fw_run_state_name(fw_run_state s);
const char *fw_fault_name(fw_fault f);

typedef enum { FW_CTRL_SMC = 0, FW_CTRL_CTC = 1, FW_CTRL_TENDON = 2 } fw_ctrl_kind;

/* Computed torque with PD: u = H^ (qdd_d + Kp e + Kd e_dot) + h^. */
typedef struct {
    double kp[FW_MAX_JOINTS];    /* 1/s^2 */
    double kd[FW_MAX_JOINTS];    /* 1/s */
} fw_ctc_params;

#define FW_LINK_WINDOW 1000      /* default ticks over which link quality is measured */

typedef struct {
    const fw_model *model;       /* nominal model the law uses */
    fw_ctrl_kind kind;
    fw_smc_params smc;
    fw_ctc_params ctc;
    fw_tendon_params tendon;
    fw_traj traj;                /* joint space; for FW_CTRL_TENDON the output q (n = 1) */
    double period_s;
    int stale_limit_ticks;       /* consecutive missed states bridged before stale_state */
    /* Limits and the state machine (fw_limits.h). All zero (a zeroed config)
     * keeps the plain behaviour: RUNNING at the first state, limits at their
     * bare value, no torque-limit, link or rate checks, zero torque at once. */
    int arm_ticks;               /* consecutive fresh ticks in ARMED before RUNNING */
    double joint_margin_rad;     /* joint_limit beyond [q_min, q_max] by this (arms) */
    double velocity_margin;      /* velocity_limit at qd_max (1 + margin) (arms) */
    int torque_limit_ticks;      /* torque_limit when a joint is clamped more ticks in a row (0: off) */
    double tau_rate_max_nm_s[FW_MAX_JOINTS];  /* torque rate limit per joint (0: none) */
    int link_window_ticks;       /* link-quality window (0: FW_LINK_WINDOW; at most FW_WINDOW_MAX) */
    double link_quality_min;     /* link_quality below this share once the window is full (0: off) */
    int overrun_budget;          /* overrun_budget when more in FW_OVERRUN_WINDOW ticks (< 0: off) */
    int frozen_ticks;            /* frozen_state after this many fresh states with q unchanged (0: off) */
    double frozen_motion_rad;    /* ... while sum |qd| dt over them exceeds this */
    int safe_ramp_ticks;         /* arms: torque ramp to zero over this many ticks */
    double safe_damping_nm_s_rad[FW_MAX_JOINTS];  /* arms: damping -D qd during the ramp */
} fw_ctrl_config;

typedef struct {
    fw_run_state state;
    fw_fault fault;
    int have_state;
    fw_state last;               /* newest accepted state */
    int misses;                  /* consecutive ticks without a fresh state */
    double t_start_s;            /* plant time of the first state: trajectory t = 0 */
    fw_smc_data smc;
    fw_tendon_data tendon;
    fw_setpoint sp;
    double S[FW_MAX_JOINTS];
    double rho[FW_MAX_JOINTS];
    double tau_raw_nm[FW_MAX_JOINTS];   /* before saturation */
    int64_t ticks, fresh_ticks, bridged_ticks, torque_clamps, tension_saturations;
    int64_t torque_rate_clamps;  /* joint-ticks where the torque rate limit acted */
    int64_t resets_accepted, resets_refused, overruns;
    int configured;              /* fw_ctrl_init accepted the configuration */
    int armed_ticks;             /* consecutive fresh passing ticks in ARMED */
    int last_finite;             /* the newest received state was finite */
    int hold;                    /* after a reset: hold hold_q instead of the trajectory */
    double hold_q[FW_MAX_JOINTS];
    int have_cmd;                /* tau_cmd holds the last command sent */
    double tau_cmd_nm[FW_MAX_JOINTS];    /* last command sent (rate limiter, ramp start) */
    double tau_fault_nm[FW_MAX_JOINTS];  /* the last command before the fault */
    int64_t safe_cmds;           /* safe commands since the fault: the ramp's tick */
    int64_t fault_tick;          /* d->ticks when the fault latched */
    int clamp_run[FW_MAX_JOINTS];        /* consecutive clamped ticks per joint */
    int frozen_run;              /* consecutive fresh states with q bit-identical to the one before */
    double frozen_motion_rad;    /* sum over them of |qd| (all joints) times the time between states */
    fw_window link;              /* 1 per fresh tick */
    fw_window overrun;           /* 1 per tick that overran */
} fw_ctrl_data;

/* Validates the configuration (gains positive and finite, n matches the model);
 * returns 0 and leaves data in INIT waiting for the first state, or -1 and
 * leaves it unconfigured in INIT (the tick then never answers). */
int fw_ctrl_init(const fw_ctrl_config *c, fw_ctrl_data *d);

/* One tick. `fresh` is this tick's newest state, or NULL when none arrived.
 * Returns 1 with *cmd filled when there is a command to send, 0 before the
 * first state (nothing to answer). */
int fw_ctrl_tick(const fw_ctrl_config *c, fw_ctrl_data *d, const fw_state *fresh, fw_command *cmd);

/* Latches a fault raised outside the tick (e.g. the lockstep watchdog). */
void fw_ctrl_fault(fw_ctrl_data *d, fw_fault f);

/* The tick just run missed its deadline by a period or more (realtime):
 * counted in the overrun window; faults overrun_budget beyond the budget. */
void fw_ctrl_overrun(const fw_ctrl_config *c, fw_ctrl_data *d);

/* Explicit reset of a latched fault: FAULT -> ARMED when the fault's
 * condition is gone (stale_state: the last tick had a fresh state;
 * nonfinite_state: the newest state is finite; joint/velocity_limit: the
 * newest state is inside the limits; link_quality: the window's share is at
 * least the minimum; overrun_budget: the window holds at most the budget).
 * Faults of the law's output (torque_limit, nonfinite_command, tension_limit,
 * output_error, model_degenerate) are reset with the law restarted from rest
 * on a hold of the present pose; if they recur the armed ticks fault again.
 * Returns 1 when accepted, 0 when refused (also when not in FAULT); both are
 * counted. */
int fw_ctrl_reset(const fw_ctrl_config *c, fw_ctrl_data *d);

/* 1 when the fault's condition still holds (what makes a reset refused). */
int fw_ctrl_fault_persists(const fw_ctrl_config *c, const fw_ctrl_data *d);

/* Share of the last link_window_ticks ticks (since the first state) that had
 * a fresh state; 1 when none were run. */
double fw_ctrl_link_quality(const fw_ctrl_data *d);

/* A lockstep run ends on the plant's clock: 1 when state s (the one just
 * received, accepted or not) carries a plant time of duration_s or later.
 * Counting received states instead would run past the plant's end whenever
 * states were lost (the first one included) and wait out the watchdog. */
int fw_ctrl_plant_time_reached(const fw_state *s, double duration_s);

#endif
