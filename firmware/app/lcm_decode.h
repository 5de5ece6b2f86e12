/* Decoding and checking of a received ARM_STATE buffer, apart from the LCM
 * port (lcm_port.c) so that the fuzz target (tests/fuzz/fuzz_lcm_state.c)
 * runs exactly the code the firmware runs on bytes from the network. */
#ifndef FW_LCM_DECODE_H
#define FW_LCM_DECODE_H

#include <stdint.h>

#include "fw_types.h"

/* What the port knows when a state arrives. */
typedef struct {
    int n;                       /* joints of the robot */
    int have_any;                /* a state has been accepted */
    int64_t newest_seq;          /* seq of the newest accepted state */
} fw_lcm_state_filter;

enum {
    FW_LCM_STATE_OK = 0,
    FW_LCM_STATE_MALFORMED = -1, /* bad fingerprint, short or long */
    FW_LCM_STATE_REJECTED = -2   /* wrong robot, repeated or reordered */
};

/* Decodes data[0..size-1] as an rcs_arm_state_t into a stack struct. On
 * FW_LCM_STATE_OK *out is the state and the filter holds its seq; otherwise
 * neither *out nor *flt is written. Allocation-free. */
int fw_lcm_decode_state(fw_lcm_state_filter *flt, const void *data, uint32_t size, fw_state *out);

#endif
