/* CAN codec of the firmware: layouts and rules in fw_can.h. Allocation-free,
 * static sizes, loops bounded by the frame length and FW_MAX_JOINTS. */
#include "fw_can.h"

#include <string.h>

#define COUNTER_BITS 4           /* classic state frames and all command frames */
#define FD_COUNTER_BITS 16       /* STATE_FD: lost and stale told apart over 2^15 states */
#define Q_BITS 24
#define QD_BITS 20
#define JOINT_BITS (Q_BITS + QD_BITS)
#define CMD_HDR_BYTES 2
#define CMD_VALUE_BITS 16

/* A frame is a sequence of little-endian fields from bit 0 (fw_can.h), so it
 * is packed and unpacked as a bit stream through a 64-bit accumulator that
 * moves 32 bits at a time, not bit by bit. Fields are at most 32 bits. */

static inline uint32_t low_bits(uint32_t v, int len)
{
    return len >= 32 ? v : v & ((1u << len) - 1u);
}

/* Byte compositions: the compiler merges them into one word access where
 * the target has unaligned loads and stores, and they do not depend on the
 * host's byte order. */
static inline uint32_t le_load32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static inline void le_store32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

typedef struct {
    uint8_t *p;                  /* next byte to write */
    uint64_t acc;                /* bits not yet written, LSB first */
    int n;                       /* their count, < 32 between calls */
} bit_writer;

static inline void bw_put(bit_writer *w, uint32_t v, int len)
{
    w->acc |= (uint64_t)low_bits(v, len) << w->n;
    w->n += len;
    if (w->n >= 32) {
        le_store32(w->p, (uint32_t)w->acc);
        w->p += 4;
        w->acc >>= 32;
        w->n -= 32;
    }
}

/* Writes the last partial word: whole bytes only, so nothing past the last
 * field's byte is touched. */
static void bw_flush(bit_writer *w)
{
    for (; w->n > 0; w->n -= 8) {
        *w->p++ = (uint8_t)w->acc;
        w->acc >>= 8;
    }
}

/* The reader loads 32 bits ahead: the frames' fields end at byte
 * (4 + JOINT_BITS * FW_MAX_JOINTS + 7) / 8 at most, so a load that starts
 * before that byte stays inside the FW_CAN_MAX_LEN bytes of the frame. */
typedef char reader_stays_in_frame[(FD_COUNTER_BITS + JOINT_BITS * FW_MAX_JOINTS + 7) / 8 + 4 <= FW_CAN_MAX_LEN ? 1 : -1];

typedef struct {
    const uint8_t *p;            /* next byte to load */
    uint64_t acc;                /* bits loaded, not yet taken */
    int n;                       /* their count */
} bit_reader;

static inline uint32_t br_get(bit_reader *r, int len)
{
    if (r->n < len) {
        r->acc |= (uint64_t)le_load32(r->p) << r->n;
        r->p += 4;
        r->n += 32;
    }
    uint32_t v = low_bits((uint32_t)r->acc, len);
    r->acc >>= len;
    r->n -= len;
    return v;
}

/* Two's complement field of len bits (2..32) to int32. */
static inline int32_t sign_extend(uint32_t u, int len)
{
    uint32_t sign = 1u << (len - 1);
    return (int32_t)(u ^ sign) - (int32_t)sign;
}

static inline int32_t br_get_signed(bit_reader *r, int len)
{
    return sign_extend(br_get(r, len), len);
}

/* The public field helpers touch only the bytes the field covers. */
void fw_can_put_bits(uint8_t *data, int start, int len, uint32_t value)
{
    if (len > 32)
        len = 32;
    if (len <= 0 || start < 0)
        return;
    int shift = start % 8;
    uint64_t mask = (uint64_t)low_bits(0xFFFFFFFFu, len) << shift;
    uint64_t bits = (uint64_t)value << shift & mask;
    uint8_t *p = data + start / 8;
    for (int i = 0; 8 * i < shift + len; ++i)
        p[i] = (uint8_t)((p[i] & ~(uint8_t)(mask >> 8 * i)) | (uint8_t)(bits >> 8 * i));
}

uint32_t fw_can_get_bits(const uint8_t *data, int start, int len)
{
    if (len > 32)
        len = 32;
    if (len <= 0 || start < 0)
        return 0;
    int shift = start % 8;
    const uint8_t *p = data + start / 8;
    uint64_t bits = 0;
    for (int i = 0; 8 * i < shift + len; ++i)
        bits |= (uint64_t)p[i] << 8 * i;
    return low_bits((uint32_t)(bits >> shift), len);
}

/* round(v / res) (C's round: halves away from zero) if it lies in
 * [-max, max] ([0, max] if unsigned_), else -1. The rounding is written out
 * so that no libm call is on the tick's path: round(x) <= max exactly when
 * x < max + 0.5 (and >= 0, as -0.0 counts, when x > -0.5); inside that range
 * the cast truncates, and x - trunc(x) is exact. */
static int to_raw(double v, double res, long max, int unsigned_, int32_t *raw)
{
    double x = v / res;
    double hi = (double)max + 0.5;
    double lo = unsigned_ ? -0.5 : -hi;
    if (!(x > lo && x < hi))
        return -1;
    int32_t t = (int32_t)x;
    double frac = x - (double)t;
    if (frac >= 0.5)
        ++t;
    else if (frac <= -0.5)
        --t;
    *raw = t;
    return 0;
}

uint32_t fw_can_base_id(fw_can_robot robot)
{
    switch (robot) {
    case FW_CAN_ROBOT_ARM2: return FW_CAN_BASE_ARM2;
    case FW_CAN_ROBOT_PUMA560: return FW_CAN_BASE_PUMA560;
    case FW_CAN_ROBOT_XJOINT: return FW_CAN_BASE_XJOINT;
    }
    return 0;
}

int fw_can_cfg_check(const fw_can_cfg *cfg)
{
    if (!cfg)
        return FW_CAN_E_ARG;
    if (cfg->variant != FW_CAN_CLASSIC && cfg->variant != FW_CAN_FDBUS)
        return FW_CAN_E_CFG;
    if (!(cfg->period_s > 0.0) || cfg->period_s > 1.0)
        return FW_CAN_E_CFG;
    switch (cfg->robot) {
    case FW_CAN_ROBOT_ARM2:
        return cfg->n_joints == 2 && cfg->n_tendons == 0 ? 0 : FW_CAN_E_CFG;
    case FW_CAN_ROBOT_PUMA560:
        return cfg->n_joints == 6 && cfg->n_tendons == 0 ? 0 : FW_CAN_E_CFG;
    case FW_CAN_ROBOT_XJOINT:
        return cfg->n_joints >= 2 && cfg->n_joints <= 6 && cfg->n_tendons == FW_MAX_TENDONS ? 0 : FW_CAN_E_CFG;
    }
    return FW_CAN_E_CFG;
}

/* Command values per tick: torques of an arm, tensions of the xjoint. */
static int cmd_values(const fw_can_cfg *cfg)
{
    return cfg->robot == FW_CAN_ROBOT_XJOINT ? cfg->n_tendons : cfg->n_joints;
}

/* Width of a state frame's COUNTER: the state seq modulo 2^bits. */
static int state_counter_bits(const fw_can_cfg *cfg)
{
    return cfg->variant == FW_CAN_FDBUS ? FD_COUNTER_BITS : COUNTER_BITS;
}

/* The frames of one direction have consecutive IDs from the first one's. */
static uint32_t state_id0(const fw_can_cfg *cfg)
{
    return fw_can_base_id(cfg->robot) +
           (cfg->variant == FW_CAN_FDBUS ? FW_CAN_OFS_STATE_FD + (uint32_t)cfg->n_joints : FW_CAN_OFS_STATE);
}

static int state_count(const fw_can_cfg *cfg)
{
    return cfg->variant == FW_CAN_FDBUS ? 1 : cfg->n_joints;
}

static int state_len(const fw_can_cfg *cfg)
{
    return cfg->variant == FW_CAN_FDBUS
               ? fw_busload_fd_len_round_up((FD_COUNTER_BITS + JOINT_BITS * cfg->n_joints + 7) / 8)
               : 6;
}

static uint32_t command_id0(const fw_can_cfg *cfg)
{
    return fw_can_base_id(cfg->robot) + (cfg->variant == FW_CAN_FDBUS ? FW_CAN_OFS_CMD_FD : FW_CAN_OFS_CMD);
}

static int command_count(const fw_can_cfg *cfg)
{
    return cfg->variant == FW_CAN_FDBUS
               ? 1
               : (cmd_values(cfg) + FW_CAN_CMD_JOINTS_PER_FRAME - 1) / FW_CAN_CMD_JOINTS_PER_FRAME;
}

/* Values in command frame k. */
static int command_frame_values(const fw_can_cfg *cfg, int k)
{
    int m = cmd_values(cfg);
    if (cfg->variant == FW_CAN_FDBUS)
        return m;
    int in_frame = m - k * FW_CAN_CMD_JOINTS_PER_FRAME;
    return in_frame > FW_CAN_CMD_JOINTS_PER_FRAME ? FW_CAN_CMD_JOINTS_PER_FRAME : in_frame;
}

static int command_len(const fw_can_cfg *cfg, int k)
{
    int bytes = CMD_HDR_BYTES + 2 * command_frame_values(cfg, k);
    return cfg->variant == FW_CAN_FDBUS ? fw_busload_fd_len_round_up(bytes) : bytes;
}

int fw_can_state_frames(const fw_can_cfg *cfg, uint32_t *ids, uint8_t *lens, int max)
{
    int e = fw_can_cfg_check(cfg);
    if (e)
        return e;
    int count = state_count(cfg);
    if ((ids || lens) && max < count)
        return FW_CAN_E_ARG;
    for (int j = 0; j < count; ++j) {
        if (ids)
            ids[j] = state_id0(cfg) + (uint32_t)j;
        if (lens)
            lens[j] = (uint8_t)state_len(cfg);
    }
    return count;
}

int fw_can_command_frames(const fw_can_cfg *cfg, uint32_t *ids, uint8_t *lens, int max)
{
    int e = fw_can_cfg_check(cfg);
    if (e)
        return e;
    int count = command_count(cfg);
    if ((ids || lens) && max < count)
        return FW_CAN_E_ARG;
    for (int k = 0; k < count; ++k) {
        if (ids)
            ids[k] = command_id0(cfg) + (uint32_t)k;
        if (lens)
            lens[k] = (uint8_t)command_len(cfg, k);
    }
    return count;
}

int fw_can_encode_state(const fw_can_cfg *cfg, const fw_state *s, fw_can_frame *frames, int max, int *count)
{
    uint32_t ids[FW_CAN_MAX_FRAMES];
    uint8_t lens[FW_CAN_MAX_FRAMES];
    if (!s || !frames || !count)
        return FW_CAN_E_ARG;
    *count = 0;
    int nf = fw_can_state_frames(cfg, ids, lens, FW_CAN_MAX_FRAMES);
    if (nf < 0)
        return nf;
    if (s->n != cfg->n_joints)
        return FW_CAN_E_CFG;
    if (max < nf)
        return FW_CAN_E_ARG;
    int32_t q[FW_MAX_JOINTS], qd[FW_MAX_JOINTS];
    for (int j = 0; j < cfg->n_joints; ++j)
        if (to_raw(s->q_rad[j], FW_CAN_Q_RES, FW_CAN_Q_RAW_MAX, 0, &q[j]) ||
            to_raw(s->qd_rad_s[j], FW_CAN_QD_RES, FW_CAN_QD_RAW_MAX, 0, &qd[j]))
            return FW_CAN_E_RANGE;
    const int cbits = state_counter_bits(cfg);
    uint32_t counter = (uint32_t)((uint64_t)s->seq & ((1u << cbits) - 1u));
    for (int i = 0; i < nf; ++i) {
        fw_can_frame *f = &frames[i];
        memset(f, 0, sizeof *f);
        f->id = ids[i];
        f->len = lens[i];
        f->fd = cfg->variant == FW_CAN_FDBUS;
        bit_writer w = {f->data, 0, 0};
        bw_put(&w, counter, cbits);
        int j0 = f->fd ? 0 : i, j1 = f->fd ? cfg->n_joints : i + 1;
        for (int j = j0; j < j1; ++j) {
            bw_put(&w, (uint32_t)q[j], Q_BITS);
            bw_put(&w, (uint32_t)qd[j], QD_BITS);
        }
        bw_flush(&w);
    }
    *count = nf;
    return 0;
}

int fw_can_encode_command(const fw_can_cfg *cfg, const fw_command *cmd, unsigned counter, fw_can_frame *frames,
                          int max, int *count)
{
    uint32_t ids[FW_CAN_MAX_FRAMES];
    uint8_t lens[FW_CAN_MAX_FRAMES];
    if (!cmd || !frames || !count)
        return FW_CAN_E_ARG;
    *count = 0;
    int nf = fw_can_command_frames(cfg, ids, lens, FW_CAN_MAX_FRAMES);
    if (nf < 0)
        return nf;
    int tendon = cfg->robot == FW_CAN_ROBOT_XJOINT;
    if (tendon ? cmd->num_tendons != cfg->n_tendons : cmd->n != cfg->n_joints)
        return FW_CAN_E_CFG;
    if (cmd->mode != FW_MODE_TORQUE && cmd->mode != FW_MODE_SAFE)
        return FW_CAN_E_RANGE;
    if (max < nf)
        return FW_CAN_E_ARG;
    int m = cmd_values(cfg);
    int32_t raw[FW_MAX_JOINTS];
    for (int i = 0; i < m; ++i) {
        int bad = tendon ? to_raw(cmd->tension_n[i], FW_CAN_TENSION_RES, FW_CAN_TENSION_RAW_MAX, 1, &raw[i])
                         : to_raw(cmd->tau_nm[i], FW_CAN_TAU_RES, FW_CAN_TAU_RAW_MAX, 0, &raw[i]);
        if (bad)
            return FW_CAN_E_RANGE;
    }
    uint32_t echo = (uint32_t)((uint64_t)cmd->state_seq & 15u);
    for (int k = 0; k < nf; ++k) {
        fw_can_frame *f = &frames[k];
        memset(f, 0, sizeof *f);
        f->id = ids[k];
        f->len = lens[k];
        f->fd = cfg->variant == FW_CAN_FDBUS;
        bit_writer w = {f->data, 0, 0};
        bw_put(&w, counter & 15u, COUNTER_BITS);
        bw_put(&w, echo, COUNTER_BITS);
        bw_put(&w, (uint32_t)cmd->mode, 8);
        int i0 = f->fd ? 0 : k * FW_CAN_CMD_JOINTS_PER_FRAME;
        int i1 = f->fd ? m : i0 + (lens[k] - CMD_HDR_BYTES) / 2;
        for (int i = i0; i < i1; ++i)
            bw_put(&w, (uint32_t)raw[i], CMD_VALUE_BITS);
        bw_flush(&w);
    }
    *count = nf;
    return 0;
}

int fw_can_rx_init(fw_can_rx *rx, const fw_can_cfg *cfg)
{
    if (!rx)
        return FW_CAN_E_ARG;
    int e = fw_can_cfg_check(cfg);
    if (e)
        return e;
    memset(rx, 0, sizeof *rx);
    rx->cfg = *cfg;
    return 0;
}

/* Index of f among the nf frames from ID id0 (len_of gives their lengths),
 * FW_CAN_E_ID or FW_CAN_E_DLC. */
static int find_frame(fw_can_rx *rx, const fw_can_frame *f, uint32_t id0, int nf,
                      int (*len_of)(const fw_can_cfg *, int))
{
    uint32_t i = f->id - id0;   /* wraps for IDs below id0 */
    if (i >= (uint32_t)nf) {
        rx->bad_id++;
        return FW_CAN_E_ID;
    }
    if (f->len != len_of(&rx->cfg, (int)i) || (f->fd != 0) != (rx->cfg.variant == FW_CAN_FDBUS)) {
        rx->bad_dlc++;
        return FW_CAN_E_DLC;
    }
    return (int)i;
}

static int state_len_of(const fw_can_cfg *cfg, int i)
{
    (void)i;
    return state_len(cfg);
}

/* Counter rules of fw_can.h for frame `bit` with counter k of `bits` bits:
 * FW_CAN_E_REPEATED, FW_CAN_E_STALE or 0 (the frame belongs to the set being
 * collected, possibly a new one). A step of 1..2^(bits-1) is new data, one
 * of more is old data (behind the last set by 2^bits - step). */
static int counter_step(fw_can_rx *rx, unsigned k, uint32_t bit, int bits)
{
    const unsigned mask = (1u << bits) - 1u, max_step = 1u << (bits - 1);
    if (rx->collecting && k == rx->counter) {
        if (rx->mask & bit) {
            rx->repeated++;
            return FW_CAN_E_REPEATED;
        }
        return 0;
    }
    int flags = 0;
    int64_t step = 1;
    if (rx->have_last) {
        unsigned d = (k - rx->last_counter) & mask;
        if (d == 0) {
            rx->repeated++;
            return FW_CAN_E_REPEATED;
        }
        if (d > max_step) {
            /* Behind the last set (by 2^bits - d): old data replayed or
             * reordered. The counter cannot tell this from a gap of d - 1 lost
             * states, so longer gaps (classic: 8 or more states, FD: 2^15 or
             * more) are refused until the counter comes round into the window. */
            rx->stale++;
            return FW_CAN_E_STALE;
        }
        step = d;
        if (d > 1) {
            flags |= FW_CAN_SKIPPED;
            rx->missed += (long)d - 1;
        }
    }
    if (rx->collecting) {
        flags |= FW_CAN_DROPPED;
        rx->dropped++;
    }
    rx->collecting = 1;
    rx->counter = (uint16_t)k;
    rx->mask = 0;
    rx->flags = flags;
    rx->pending_step = step;
    return 0;
}

/* Marks frame `bit` received; 1 when the set is complete. */
static int complete_set(fw_can_rx *rx, uint32_t bit, int nf)
{
    rx->mask |= bit;
    if (rx->mask != (1u << nf) - 1u)
        return 0;
    rx->seq = rx->have_last ? rx->seq + rx->pending_step : (int64_t)rx->counter;
    rx->have_last = 1;
    rx->last_counter = rx->counter;
    rx->collecting = 0;
    rx->complete++;
    return 1;
}

int fw_can_rx_state(fw_can_rx *rx, const fw_can_frame *f, fw_state *out)
{
    if (!rx || !f || !out)
        return FW_CAN_E_ARG;
    int e = fw_can_cfg_check(&rx->cfg);
    if (e)
        return e;
    int nf = state_count(&rx->cfg);
    int i = find_frame(rx, f, state_id0(&rx->cfg), nf, state_len_of);
    if (i < 0)
        return i;
    int fd = rx->cfg.variant == FW_CAN_FDBUS;
    int j0 = fd ? 0 : i, j1 = fd ? rx->cfg.n_joints : i + 1;
    double q[FW_MAX_JOINTS], qd[FW_MAX_JOINTS];
    bit_reader r = {f->data, 0, 0};
    const int cbits = state_counter_bits(&rx->cfg);
    unsigned counter = br_get(&r, cbits);
    for (int j = j0; j < j1; ++j) {
        int32_t rq = br_get_signed(&r, Q_BITS);
        int32_t rqd = br_get_signed(&r, QD_BITS);
        if (rq < -FW_CAN_Q_RAW_MAX || rqd < -FW_CAN_QD_RAW_MAX) {
            rx->bad_range++;
            return FW_CAN_E_RANGE;
        }
        q[j] = rq * FW_CAN_Q_RES;
        qd[j] = rqd * FW_CAN_QD_RES;
    }
    uint32_t bit = 1u << i;
    e = counter_step(rx, counter, bit, cbits);
    if (e)
        return e;
    for (int j = j0; j < j1; ++j) {
        rx->state.q_rad[j] = q[j];
        rx->state.qd_rad_s[j] = qd[j];
    }
    if (!complete_set(rx, bit, nf))
        return FW_CAN_OK;
    rx->state.n = rx->cfg.n_joints;
    rx->state.seq = rx->seq;
    rx->state.t_s = (double)rx->seq * rx->cfg.period_s;
    *out = rx->state;
    return FW_CAN_READY | rx->flags;
}

int fw_can_rx_command(fw_can_rx *rx, const fw_can_frame *f, int64_t ref_seq, fw_command *out)
{
    if (!rx || !f || !out)
        return FW_CAN_E_ARG;
    int e = fw_can_cfg_check(&rx->cfg);
    if (e)
        return e;
    int nf = command_count(&rx->cfg);
    int k = find_frame(rx, f, command_id0(&rx->cfg), nf, command_len);
    if (k < 0)
        return k;
    int tendon = rx->cfg.robot == FW_CAN_ROBOT_XJOINT;
    int fd = rx->cfg.variant == FW_CAN_FDBUS;
    int i0 = fd ? 0 : k * FW_CAN_CMD_JOINTS_PER_FRAME;
    int i1 = i0 + command_frame_values(&rx->cfg, k);
    bit_reader r = {f->data, 0, 0};
    unsigned counter = br_get(&r, COUNTER_BITS);
    uint32_t echo = br_get(&r, COUNTER_BITS);
    uint32_t mode = br_get(&r, 8);
    if (mode > (uint32_t)FW_MODE_SAFE) {
        rx->bad_range++;
        return FW_CAN_E_RANGE;
    }
    double v[FW_MAX_JOINTS];
    for (int i = i0; i < i1; ++i) {
        if (tendon) {
            uint32_t raw = br_get(&r, CMD_VALUE_BITS);
            if (raw > (uint32_t)FW_CAN_TENSION_RAW_MAX) {
                rx->bad_range++;
                return FW_CAN_E_RANGE;
            }
            v[i] = raw * FW_CAN_TENSION_RES;
        } else {
            int32_t raw = br_get_signed(&r, CMD_VALUE_BITS);
            if (raw < -FW_CAN_TAU_RAW_MAX) {
                rx->bad_range++;
                return FW_CAN_E_RANGE;
            }
            v[i] = raw * FW_CAN_TAU_RES;
        }
    }
    /* The frames of one command must name the same state. */
    if (rx->collecting && counter == rx->counter && rx->mask && echo != ((uint64_t)rx->command.state_seq & 15u)) {
        rx->bad_range++;
        return FW_CAN_E_RANGE;
    }
    uint32_t bit = 1u << k;
    e = counter_step(rx, counter, bit, COUNTER_BITS);
    if (e)
        return e;
    if (rx->mask == 0)
        rx->command.mode = FW_MODE_TORQUE;
    if (mode == (uint32_t)FW_MODE_SAFE)
        rx->command.mode = FW_MODE_SAFE;
    /* The newest seq at or before ref_seq whose low 4 bits are echo, in
     * modular arithmetic: ref_seq comes off the wire and may sit at either
     * end of int64. */
    const uint64_t back = ((uint64_t)ref_seq - echo) & 15u;
    rx->command.state_seq = (int64_t)((uint64_t)ref_seq - back);
    for (int i = i0; i < i1; ++i) {
        if (tendon)
            rx->command.tension_n[i] = v[i];
        else
            rx->command.tau_nm[i] = v[i];
    }
    if (!complete_set(rx, bit, nf))
        return FW_CAN_OK;
    rx->command.n = tendon ? 0 : rx->cfg.n_joints;
    rx->command.num_tendons = tendon ? rx->cfg.n_tendons : 0;
    rx->command.t_s = (double)rx->command.state_seq * rx->cfg.period_s;
    *out = rx->command;
    return FW_CAN_READY | rx->flags;
}

int fw_can_frame_set(const fw_can_cfg *cfg, int n_buses, int bus, fw_bus_frame *out, int max)
{
    uint32_t ids[FW_CAN_MAX_FRAMES];
    uint8_t slens[FW_CAN_MAX_FRAMES], clens[FW_CAN_MAX_FRAMES];
    if (!out)
        return FW_CAN_E_ARG;
    int ns = fw_can_state_frames(cfg, ids, slens, FW_CAN_MAX_FRAMES);
    if (ns < 0)
        return ns;
    int nc = fw_can_command_frames(cfg, ids, clens, FW_CAN_MAX_FRAMES);
    if (nc < 0)
        return nc;
    int fd = cfg->variant == FW_CAN_FDBUS;
    if (n_buses < 1 || n_buses > cfg->n_joints || (fd && n_buses != 1) || bus < 0 || bus >= n_buses)
        return FW_CAN_E_CFG;
    int count = 0;
    for (int j = 0; j < ns + nc; ++j) {
        int is_state = j < ns;
        int on = is_state ? (fd ? 0 : j * n_buses / cfg->n_joints) : (j - ns) % n_buses;
        if (on != bus)
            continue;
        if (count >= max)
            return FW_CAN_E_ARG;
        fw_bus_frame *b = &out[count++];
        b->fd = (uint8_t)fd;
        b->ext = 0;
        b->brs = (uint8_t)fd;
        b->len = is_state ? slens[j] : clens[j - ns];
        b->per_tick = 1;
    }
    return count;
}
