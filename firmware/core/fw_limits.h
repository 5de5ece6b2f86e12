/* Every limit the firmware enforces, with its number and its reason (in the
 * spirit of libfranka's rate_limiting.h), and the small pieces that enforce
 * them: the torque rate limiter, the safe-reaction ramp and the sliding
 * windows of the link-quality and overrun-budget faults. Allocation-free.
 *
 * Margin for lost packets. A packet the plant does not get leaves the last
 * command acting; a state the firmware does not get is bridged (constant
 * velocity). The limits leave room for FW_LOST_PACKETS = 3 lost packets in a
 * row (libfranka's kTolNumberPacketsLost): the freshness bridge (--stale-ticks,
 * default 20) spans more than 3 ticks, so 3 lost states never fault; the
 * torque rate limit acts per tick, so after 3 lost commands the step the plant
 * sees is at most (3 + 1) Ts rate, with the suggested rate 4 * 1 ms * tau_max /
 * 25 ms = 0.16 tau_max (a drive slewing full scale in 6.25 ms follows it); the joint and velocity
 * faults sit a margin beyond the robot file's range and speed (0.05 rad,
 * 10 %), so the motion of 3 unanswered ticks near a limit is not a fault by
 * itself, and they are checked on measured states only, never on bridged ones.
 *
 *   limit             number (default)                          reason, reaction
 *   ----------------  ----------------------------------------  ------------------------------------
 *   torque            |tau_i| <= tau_max_nm (robot file)        actuator/drive limit: clamp, counted
 *                                                               per joint-tick (torque_clamps)
 *   torque_limit      clamp on one joint > --torque-limit-ms    the law is saturated, not tracking:
 *                     consecutive ms (50)                       fault torque_limit
 *   torque rate       |tau_i(k) - tau_i(k-1)| <= Ts rate_i,     drive current slew / gearbox shock:
 *                     rate = --torque-rate-max-nm-s (default    clamp, counted per joint-tick
 *                     off: the paper's sgn relay steps 18.7 N m (torque_rate_clamps); the first
 *                     per tick, its gain 75; suggested          command after init is the limiter's
 *                     tau_max / FW_TAU_RATE_RISE_S, 2000 N m/s  start, not limited
 *                     for arm2)
 *   velocity          |qd_i| <= qd_max_rad_s (1 + margin),      robot file's joint speed limit:
 *                     --velocity-margin 0.1                     fault velocity_limit
 *   joint range       q_min - m <= q_i <= q_max + m,            mechanical stops: fault joint_limit
 *                     m = --joint-margin-rad 0.05 rad
 *   freshness         <= --stale-ticks (20) bridged ticks       fault stale_state
 *   link quality      share of fresh ticks over the last         a link losing more than half its
 *                     --link-window-ticks (1000) >=              packets cannot be bridged:
 *                     --link-quality-min (0.5), once full        fault link_quality
 *   overrun budget    <= --overrun-budget (10) overruns in the   the tick cannot keep its 1 kHz:
 *                     last FW_OVERRUN_WINDOW (1000) ticks        fault overrun_budget (realtime;
 *                     (the default with SCHED_FIFO granted;      an overrun: a deadline missed by
 *                     a normal thread counts, does not fault)    a period, skipped to the next)
 *   tensions          [f_min, f_max] (tendon robot)             tendons only pull: clip, counted;
 *                                                               pinned > --pin-ms: tension_limit
 *
 * Safe reaction after any fault (FW_MODE_SAFE on every command from the
 * fault tick on): an arm ramps its torque linearly from the last command
 * sent to zero over --safe-ramp-ticks R (100 = 0.1 s), with joint damping
 * -D qd added on ticks with a fresh measured state (D = --safe-damping-nm-s-rad,
 * 0.5 for arm2, 20 for serial arms), clamped at tau_max; the command R ticks
 * after the fault tick and every later one is exactly zero. The tendon robot
 * commands its minimum tensions f_min at once (tendons must stay taut). */
#ifndef FW_LIMITS_H
#define FW_LIMITS_H

#include <stdint.h>

#define FW_LOST_PACKETS 3                 /* lost packets in a row the limits leave room for */
#define FW_TAU_RATE_RISE_S 0.025          /* suggested rate: full-scale torque in 25 ms */
#define FW_DEFAULT_ARM_TICKS 10
#define FW_DEFAULT_JOINT_MARGIN_RAD 0.05
#define FW_DEFAULT_VELOCITY_MARGIN 0.1
#define FW_DEFAULT_TORQUE_LIMIT_MS 50.0
#define FW_DEFAULT_LINK_WINDOW_TICKS 1000
#define FW_DEFAULT_LINK_QUALITY_MIN 0.5
#define FW_DEFAULT_OVERRUN_BUDGET 10
#define FW_OVERRUN_WINDOW 1000            /* ticks over which overruns are budgeted */
#define FW_DEFAULT_SAFE_RAMP_TICKS 100
/* frozen_state: 20 states or more in a row with q unchanged to the bit while
 * the measured velocity integrates to more than 1e-3 rad per 20 states (2.6
 * counts of a 2^14 encoder; a mean speed of 0.05 rad/s summed over the
 * joints); at rest qd noise of ~1e-3 rad/s gives a mean of ~2e-3 rad/s. */
#define FW_DEFAULT_FROZEN_TICKS 20
#define FW_DEFAULT_FROZEN_MOTION_RAD 1e-3
#define FW_DEFAULT_SAFE_DAMPING_ARM2 0.5  /* N m s/rad */
#define FW_DEFAULT_SAFE_DAMPING_SERIAL 20.0

/* Sliding window of the last `size` ticks, one bit per tick. */
#define FW_WINDOW_MAX 16384
typedef struct {
    uint32_t bits[FW_WINDOW_MAX / 32];
    int size;                    /* ticks in the window (1..FW_WINDOW_MAX; 0: off) */
    int len;                     /* ticks pushed so far, at most size */
    int pos;                     /* next slot */
    int ones;                    /* set bits among the last len ticks */
} fw_window;

/* size is clipped to [0, FW_WINDOW_MAX]. */
void fw_window_init(fw_window *w, int size);
void fw_window_push(fw_window *w, int one);
/* Sets the bit of the newest tick (no-op when it is set or none was pushed). */
void fw_window_mark_last(fw_window *w);
int fw_window_full(const fw_window *w);
/* ones / len, 1 for an empty window. */
double fw_window_share(const fw_window *w);

/* Rate limit: returns the value nearest `want` within prev +- max_step
 * (max_step <= 0: no limit). *clamped is set to 1 when it acted. */
double fw_rate_limit(double want, double prev, double max_step, int *clamped);

/* The arms' safe reaction at tick j after the fault (j = 0 is the fault
 * tick): (1 - (j + 1) / R) tau_last - D qd for j < R, clamped at
 * +-tau_max; exactly 0 for j >= R (R = 0: 0 at once). */
double fw_safe_ramp(int j, int R, double tau_last, double D, double qd, double tau_max);

#endif
