/* Reads an excitation file (.exc, the identification generator's output, the
 * robot-file syntax) into a Fourier trajectory (fw_traj.h):
 *   kind = joint | tension   robot = NAME   num_joints = N   harmonics = H
 *   base_frequency_hz = F    q0 = [N]       fourier_a = [N*H]  fourier_b = [N*H]
 * (a, b joint-major: a_11..a_1H, a_21..). kind = tension gives the tendon
 * tensions in N (q0 is then the offset tension f0), for the tendon robot.
 * Refused: another robot, wrong counts, H > FW_TRAJ_MAX_HARMONICS, unknown
 * keys, a start not at rest (qd(0), qdd(0) != 0), and for joints positions
 * outside [q_min, q_max] or speeds above qd_max anywhere on the period
 * (sampled). kind = sweep: joint-by-joint constant-velocity sweeps
 * (fw_traj.h; keys in excitation_load.c). Init time only; static storage. */
#ifndef FW_EXCITATION_LOAD_H
#define FW_EXCITATION_LOAD_H

#include <stddef.h>

#include "fw_model.h"
#include "fw_traj.h"

/* Fills *tr (shape, n, q0_rad, fourier, tf_s = cycles periods); *is_tension
 * says which kind. 0, or -1 with "path: reason" in err. */
int fw_excitation_load(const char *path, const fw_model *m, int cycles, fw_traj *tr, int *is_tension, char *err,
                       size_t errlen);

#endif
