/* The SocketCAN protocol of the firmware: frame layouts, an
 * allocation-free codec between fw_state / fw_command and CAN frames, and the
 * frame set of each robot for the bus-load budget (fw_busload.h).
 * firmware/can/rcs.dbc describes the same frames for cantools / candump.
 *
 * Signals: little endian (Intel, DBC "@1"), bit b of a frame is bit b % 8 of
 * byte b / 8, each signal LSB first at its start bit. Unused bits are 0.
 *
 *   signal      bits  type    resolution   range (raw)                   invalid raw
 *   COUNTER      4    uint    1            0..15 (STATE_FD: 16 bits,     -
 *                                         0..65535)
 *   Q            24   int     1e-5 rad     +-83.88607 rad (+-8388607)     -8388608
 *   QD           20   int     1e-4 rad/s   +-52.4287 rad/s (+-524287)     -524288
 *   STATE_ECHO   4    uint    1            0..15 (= state seq mod 16)     -
 *   MODE         8    uint    1            0 torque, 1 safe               2..255
 *   TAU          16   int     0.01 N m     +-327.67 N m (+-32767)         -32768
 *   TENSION      16   uint    0.01 N       0..655.34 N (0..65534)         65535
 *
 * Encoding rounds to the nearest step and refuses (FW_CAN_E_RANGE) a value
 * outside the range or non-finite: never a silent clamp. Decoding refuses the
 * invalid raw values (a drive reports a failed sensor with them).
 *
 * Frames (11-bit IDs; base 0x100 arm2, 0x200 puma560, 0x300 xjoint; lower
 * ID, higher priority, so commands win arbitration):
 *   base + 0x10 + k  CMD_k    classic, firmware -> plant: COUNTER @0,
 *                    STATE_ECHO @4, MODE @8, then TAU of joints 3k..3k+2
 *                    (int16 @16, @32, @48), len 2 + 2 * joints in it;
 *                    xjoint: k = 0 only, TENSION_1, TENSION_2 @16, @32, len 6
 *   base + 0x20 + j  STATE_j  classic, plant -> firmware, joint j: COUNTER @0,
 *                    Q @4, QD @28, len 6 (one frame per joint: each drive
 *                    sends its own encoder frame)
 *   base + 0x40      CMD_FD   CAN FD, as CMD_0 with all joints (or tendons),
 *                    len 2 + 2n rounded up to a CAN FD length
 *   base + 0x50 + n  STATE_FD CAN FD, all n joints: COUNTER (16 bits) @0,
 *                    Q_j @16 + 44 j, QD_j @40 + 44 j, len ceil((16 + 44 n) / 8)
 *                    rounded up to a CAN FD length (arm2 0x152: 16, puma
 *                    0x256: 48, xjoint 0x352..0x356: 16, 20, 24, 32, 48)
 *
 * Counters: a state frame's COUNTER is the state's seq mod 16 (classic) or
 * mod 65536 (STATE_FD), all frames of one state share it; the command's
 * STATE_ECHO is the seq mod 16 of the state it answers, its COUNTER the
 * sender's own rolling counter (mod 16). A receiver collects the frames of
 * one counter value until the set is complete, and reports: the same counter
 * as the last complete set, or a frame twice in a set (FW_CAN_E_REPEATED,
 * rejected); counter values missing since the last complete set
 * (FW_CAN_SKIPPED, the newest data is still used) when the step from the last
 * set is 2..M/2 (M = 2^bits: classic FW_CAN_MAX_STEP = 8, STATE_FD
 * FW_CAN_FD_MAX_STEP = 32768); a counter 1..M/2 - 1 behind the last set (step
 * M/2 + 1..M - 1: stale data, replayed or reordered, FW_CAN_E_STALE,
 * rejected); a set abandoned incomplete because the next counter began
 * (FW_CAN_DROPPED). A 4-bit counter cannot tell 8 or more lost states from
 * stale data, and after 16 or more it loses a multiple of 16 from the seq;
 * the 16-bit STATE_FD counter keeps seq and t in step with the plant's across
 * any silence shorter than 32768 states (32 s at 1 kHz).
 *
 * Frame sets at 1 kHz (fw_can_frame_set, load from fw_busload_tick):
 *   classic 1 Mbit/s: arm2 2 x STATE (6 B) + CMD_0 (6 B): 345 bits, 34.5 %;
 *   puma560 on one bus 6 x STATE + 2 x CMD (8 B): 960 bits, 96 % (warned), so
 *   two buses: joints 1-3 + CMD_0 / joints 4-6 + CMD_1, 480 bits, 48 % each;
 *   xjoint n joints: n x STATE + CMD_0 (6 B): n = 2: 34.5 %, n = 6: 80.5 %
 *   (warned) or two buses 46 % / 34.5 %.
 *   CAN FD 1 Mbit/s / 5 Mbit/s (BRS): one STATE_FD + one CMD_FD per tick:
 *   arm2 12.5 %, puma560 21.0 %, xjoint n = 2: 12.5 %.
 *   One state and one command frame per joint (puma560: 12 frames) does not
 *   fit: 126 % and more, refused. */
#ifndef FW_CAN_H
#define FW_CAN_H

#include <stdint.h>

#include "fw_busload.h"
#include "fw_types.h"

#define FW_CAN_MAX_LEN 64

typedef struct {
    uint32_t id;                 /* 11-bit ID */
    uint8_t len;                 /* data bytes */
    uint8_t fd;                  /* 1: CAN FD frame (with BRS) */
    uint8_t data[FW_CAN_MAX_LEN];
} fw_can_frame;

typedef enum { FW_CAN_ROBOT_ARM2 = 0, FW_CAN_ROBOT_PUMA560 = 1, FW_CAN_ROBOT_XJOINT = 2 } fw_can_robot;
typedef enum { FW_CAN_CLASSIC = 0, FW_CAN_FDBUS = 1 } fw_can_variant;

typedef struct {
    fw_can_robot robot;
    fw_can_variant variant;
    int n_joints;                /* arm2 2, puma560 6, xjoint 2..6 */
    int n_tendons;               /* xjoint 2, arms 0 */
    double period_s;             /* tick period: t_s = seq * period_s on decode */
} fw_can_cfg;

/* Resolutions and raw limits (see the table above). */
#define FW_CAN_Q_RES 1e-5
#define FW_CAN_QD_RES 1e-4
#define FW_CAN_TAU_RES 1e-2
#define FW_CAN_TENSION_RES 1e-2
#define FW_CAN_Q_RAW_MAX 8388607L
#define FW_CAN_QD_RAW_MAX 524287L
#define FW_CAN_TAU_RAW_MAX 32767L
#define FW_CAN_TENSION_RAW_MAX 65534L

#define FW_CAN_BASE_ARM2 0x100u
#define FW_CAN_BASE_PUMA560 0x200u
#define FW_CAN_BASE_XJOINT 0x300u
#define FW_CAN_OFS_CMD 0x10u
#define FW_CAN_OFS_STATE 0x20u
#define FW_CAN_OFS_CMD_FD 0x40u
#define FW_CAN_OFS_STATE_FD 0x50u
#define FW_CAN_CMD_JOINTS_PER_FRAME 3

/* Most frames of one direction of one tick (classic puma560: 6 states). */
#define FW_CAN_MAX_FRAMES FW_MAX_JOINTS

enum {
    /* accepted (bit flags, >= 0) */
    FW_CAN_OK = 0,               /* accepted, the set is not complete yet */
    FW_CAN_READY = 1,            /* accepted, the set is complete: *out written */
    FW_CAN_SKIPPED = 2,          /* counter values were missed before this set */
    FW_CAN_DROPPED = 4,          /* an incomplete set was abandoned for this one */
    /* rejected (< 0): nothing is used */
    FW_CAN_E_ID = -1,            /* unknown ID for this robot and variant */
    FW_CAN_E_DLC = -2,           /* wrong data length (or FD flag) for the ID */
    FW_CAN_E_REPEATED = -3,      /* counter repeated: stale or duplicated data */
    FW_CAN_E_RANGE = -4,         /* value out of range, invalid raw or non-finite */
    FW_CAN_E_CFG = -5,           /* bad configuration or sizes */
    FW_CAN_E_ARG = -6,           /* null pointer, too small a buffer */
    FW_CAN_E_STALE = -7          /* counter behind the last set: stale data */
};

/* Largest counter step accepted as new data: classic 8 (7 states lost in
 * between), STATE_FD 32768. */
#define FW_CAN_MAX_STEP 8
#define FW_CAN_FD_MAX_STEP 32768

/* A receiver: collects the frames of one direction (state or command). */
typedef struct {
    fw_can_cfg cfg;
    int have_last;               /* a complete set has been received */
    uint16_t last_counter;       /* its counter */
    int collecting;              /* a set is being collected */
    uint16_t counter;            /* its counter */
    uint32_t mask;               /* frames of it received */
    int flags;                   /* SKIPPED / DROPPED of the set being collected */
    int64_t seq;                 /* unwrapped seq of the last complete state */
    int64_t pending_step;        /* counter step of the set being collected */
    fw_state state;              /* the state being collected */
    fw_command command;          /* the command being collected */
    /* counts */
    long complete, repeated, stale, missed, dropped, bad_id, bad_dlc, bad_range;
} fw_can_rx;

/* 0 if cfg describes one of the robots (n_joints, n_tendons, period), else FW_CAN_E_CFG. */
int fw_can_cfg_check(const fw_can_cfg *cfg);

/* Base ID of the robot. */
uint32_t fw_can_base_id(fw_can_robot robot);

/* Number and lengths of the frames: fills up to max entries of ids/lens (may
 * be NULL) and returns the count, or a negative error. */
int fw_can_state_frames(const fw_can_cfg *cfg, uint32_t *ids, uint8_t *lens, int max);
int fw_can_command_frames(const fw_can_cfg *cfg, uint32_t *ids, uint8_t *lens, int max);

/* Encodes one state (s->n must be cfg->n_joints; COUNTER = seq mod 16, STATE_FD mod 65536) into
 * frames[0..*count-1]. 0 or a negative error (no frame is valid then). */
int fw_can_encode_state(const fw_can_cfg *cfg, const fw_state *s, fw_can_frame *frames, int max,
                        int *count);

/* Encodes a command (arms: cmd->n == n_joints torques; xjoint: num_tendons
 * tensions) with the sender's rolling counter (mod 16) and STATE_ECHO =
 * cmd->state_seq mod 16. */
int fw_can_encode_command(const fw_can_cfg *cfg, const fw_command *cmd, unsigned counter,
                          fw_can_frame *frames, int max, int *count);

/* Resets a receiver for cfg (0 or FW_CAN_E_CFG). */
int fw_can_rx_init(fw_can_rx *rx, const fw_can_cfg *cfg);

/* Feeds one received state frame. On FW_CAN_READY (flag) *out holds the
 * complete state: seq unwrapped from the counters (the first set gives its
 * counter), t_s = seq * period_s. */
int fw_can_rx_state(fw_can_rx *rx, const fw_can_frame *f, fw_state *out);

/* Feeds one received command frame. On FW_CAN_READY *out holds the command;
 * its state_seq is the latest seq <= ref_seq with STATE_ECHO = seq mod 16
 * (ref_seq: the newest state the plant sent). */
int fw_can_rx_command(fw_can_rx *rx, const fw_can_frame *f, int64_t ref_seq, fw_command *out);

/* The frame set of one tick (both directions) for the load budget, split over
 * n_buses buses (classic: state frame j on bus j * n_buses / n_joints, command
 * frame k on bus k % n_buses; CAN FD: n_buses must be 1): the frames of bus
 * `bus` into out[0..max-1]; returns the count or a negative error. */
int fw_can_frame_set(const fw_can_cfg *cfg, int n_buses, int bus, fw_bus_frame *out, int max);

/* Little-endian (Intel) bit field access, exposed for tests and tools. */
void fw_can_put_bits(uint8_t *data, int start, int len, uint32_t value);
uint32_t fw_can_get_bits(const uint8_t *data, int start, int len);

#endif
