/* The byte stream between the microcontroller image and its host bridge
 * (firmware/mcu, host/mcu_bridge): messages of a 1-byte type, a 2-byte little-
 * endian length and the payload. The CAN frames are the DBC's (fw_can.h);
 * the rest is the boot configuration and the telemetry of each tick.
 *   host -> MCU: BOOT (options as `key = value` lines, a NUL, the robot file),
 *                FRAME (a received CAN frame) or STATE (fw_link_state: the
 *                state in full precision, to compare with rcs-fw over LCM
 *                without the CAN resolution), TICK (the 1 kHz timer fired:
 *                fw_link_tick_in), QUIT
 *   MCU -> host: HELLO (Ethernet: the image listens; the host sends BOOT after it),
 *                PARAM (one CTRL_CONFIG figure: 8-byte double, name), READY
 *                or ERROR (text) after BOOT, FRAME (command frames), TICK
 *                (fw_link_tick_out after each tick), DONE (fw_link_done)
 * Records hold only 8-byte fields: the same layout on both sides. */
#ifndef FW_LINK_H
#define FW_LINK_H

#include <stdint.h>

#include "fw_types.h"

enum {
    FW_LINK_BOOT = 'B', FW_LINK_FRAME = 'F', FW_LINK_STATE = 'S', FW_LINK_TICK = 'T', FW_LINK_QUIT = 'Q',
    FW_LINK_PARAM = 'P', FW_LINK_READY = 'R', FW_LINK_ERROR = 'E', FW_LINK_DONE = 'D', FW_LINK_HELLO = 'H'
};
#define FW_LINK_HEADER 3
#define FW_LINK_MAX_PAYLOAD 65535

/* FRAME payload: id (2 bytes LE), fd (1), len (1), data[len]. */

typedef struct {
    int64_t seq, n;
    double t_s, q_rad[FW_MAX_JOINTS], qd_rad_s[FW_MAX_JOINTS];
} fw_link_state;

typedef struct {
    int64_t resets;              /* CTRL_RESET messages since the last tick */
    int64_t stale;               /* the host's lockstep timeout: fault stale_state, answer once */
} fw_link_tick_in;

typedef struct {
    int64_t ticks, state, fault, fault_tick, fresh_ticks, bridged_ticks;
    int64_t torque_clamps, torque_rate_clamps, tension_saturations, resets_accepted, resets_refused;
    int64_t have_command, states_received, frames_refused, sets_dropped;
    int64_t tick_systicks;       /* SysTick counts of fw_ctrl_tick */
    int64_t codec_systicks;      /* SysTick counts of this tick's CAN decode + encode */
    int64_t cmd_state_seq, cmd_mode, cmd_n, cmd_num_tendons;
    double cmd_t_s;
    double link_quality;
    double out[FW_MAX_JOINTS];   /* the command before the CAN encoding: torques or tensions */
} fw_link_tick_out;

typedef struct {
    int64_t stack_used_bytes, stack_size_bytes;   /* the tick loop's high-water (painted after boot) */
    int64_t boot_stack_used_bytes;                 /* the boot's (configuration, gain design) */
    int64_t max_tick_systicks, max_codec_systicks;
    int64_t calib_instructions, calib_systicks;    /* a loop of known length */
} fw_link_done;

#endif
