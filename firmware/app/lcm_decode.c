#include "lcm_decode.h"

#include <string.h>

#include "rcs_arm_state_t.h"

int fw_lcm_decode_state(fw_lcm_state_filter *flt, const void *data, uint32_t size, fw_state *out)
{
    rcs_arm_state_t m;
    const int used = rcs_arm_state_t_decode(data, 0, (int)size, &m);
    if (used < 0 || (uint32_t)used != size) return FW_LCM_STATE_MALFORMED;
    if (m.num_joints != flt->n || (flt->have_any && m.seq <= flt->newest_seq)) return FW_LCM_STATE_REJECTED;
    flt->have_any = 1;
    flt->newest_seq = m.seq;
    memset(out, 0, sizeof *out);
    out->seq = m.seq;
    out->t_s = (double)m.t_us * 1e-6;
    out->n = m.num_joints;
    for (int i = 0; i < FW_MAX_JOINTS; ++i) {
        out->q_rad[i] = m.q_rad[i];
        out->qd_rad_s[i] = m.qd_rad_s[i];
    }
    return FW_LCM_STATE_OK;
}
