/* The firmware's port to the plant (the transport seam): states in,
 * commands out. The control code sees only fw_state / fw_command; one
 * implementation per transport (lcm_port.c, can_port.c). */
#ifndef FW_PORT_H
#define FW_PORT_H

#include <stdint.h>

#include "fw_types.h"

typedef struct {
    int64_t states_received;     /* well-formed, accepted */
    int64_t states_malformed;    /* undecodable or wrong size */
    int64_t states_rejected;     /* decodable but wrong joint count or not newer */
    int64_t commands_sent;
    int64_t send_errors;
    /* CAN only (0 over LCM): why frames were refused, from the codec's counts. */
    int64_t frames_bad_id;       /* an ID of the robot's block not in its frame set */
    int64_t frames_bad_dlc;      /* wrong length or FD flag for the ID */
    int64_t frames_bad_range;    /* an invalid raw value */
    int64_t frames_repeated;     /* the last set's counter again, or a frame twice in a set */
    int64_t frames_stale;        /* counter behind the last set */
    int64_t frames_other;        /* extended, RTR or error frames, wrong MTU */
    int64_t frames_lost_kernel;  /* dropped by the kernel: socket receive queue full */
    int64_t sets_dropped;        /* state frame sets abandoned incomplete */
    int64_t bus_off_events;      /* error frames with CAN_ERR_BUSOFF (also in frames_other): fault bus_off */
} fw_port_counters;

typedef struct fw_port {
    void *impl;
    fw_port_counters c;
    /* Handles everything pending, waiting at most timeout_us (0: never
     * blocks). Returns 1 and the newest new state in *out when one arrived. */
    int (*poll_state)(struct fw_port *p, fw_state *out, int64_t timeout_us);
    int (*send_command)(struct fw_port *p, const fw_command *cmd);
} fw_port;

#endif
