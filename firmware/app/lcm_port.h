/* LCM side of the firmware app: the state/command port over LCM and the
 * telemetry every transport publishes on LCM (setpoint, status, config), so
 * one lcm-logger file holds the whole run. Encode into static buffers plus
 * lcm_publish(), and raw lcm_subscribe() plus decode into a stack struct:
 * both measured allocation-free (the generated *_publish() mallocs). */
#ifndef FW_LCM_PORT_H
#define FW_LCM_PORT_H

#include <stdint.h>

#include "fw_controller.h"
#include "port.h"

typedef struct {
    const char *robot, *controller, *clock_mode;
    int64_t wall_us;
    int64_t overruns;
    double period_p50_us, period_p99_us, period_p999_us, period_max_us;
    double compute_p50_us, compute_p99_us, compute_p999_us, compute_max_us;
} fw_status_extra;

/* Opens LCM (url may be NULL for LCM's default). With port non-NULL it is
 * also the state/command port: it subscribes to ARM_STATE and fills *port;
 * with NULL (another transport carries state and commands) LCM only carries
 * the telemetry. */
int fw_lcm_open(const char *url, int num_joints, fw_port *port);
void fw_lcm_close(void);
/* The same port and telemetry in a process that carries the messages itself
 * (rcs-batch): every message encoded as over LCM goes to sink (channel, the
 * encoded bytes), and the states come in as encoded ARM_STATE buffers through
 * fw_lcm_feed_state, decoded and filtered as a received message is. */
typedef void (*fw_lcm_sink)(const char *channel, const uint8_t *data, uint32_t size, void *user);
/* udpm: poll states busily for spin_us before each wait (0: wait at once). */
void fw_lcm_set_spin(int spin_us);

int fw_lcm_open_sink(fw_lcm_sink sink, void *user, int num_joints, fw_port *port);
void fw_lcm_feed_state(const void *data, uint32_t size);
/* CTRL_RESET messages received since the last call (handled by the state
 * port's poll over LCM; drain != 0 handles pending LCM input first, without
 * blocking, for the other transports). */
int fw_lcm_take_resets(int drain);
void fw_lcm_publish_setpoint(const fw_ctrl_data *d, int n);
void fw_lcm_publish_tendon_setpoint(const fw_ctrl_data *d, int output);
void fw_lcm_publish_status(const fw_ctrl_data *d, const fw_port *p, const fw_status_extra *x);
/* names/values: the controller configuration, published on CTRL_CONFIG. */
void fw_lcm_publish_config(const char *robot, const char *kind, int count, const char *const *names,
                           const double *values, double t_s);

#endif
