// A run from the CAN bus: a `candump -L` log of the drives' frames decoded
// with the DBC (firmware/can/rcs.dbc, read by the simulator's rcs::load_dbc): the state frames' Q (rad) per joint
// and the command frames' TAU (N m), at the DBC's resolution (1e-5 rad,
// 0.01 N m in rcs.dbc; the rounding acts as uniform noise of 0.0029 N m RMS
// on the torque). The frames of the robot are those whose message name starts
// with its name in capitals (ARM2_...): *_STATE_* carry Q_j (or Q of joint j
// in *_STATE_j), *_CMD_* carry TAU_j. A state is complete when every joint's
// Q has come since the last one; it is state k, at t = k dt (the control
// period: the bus carries no plant time); the torque over [t_{k-1}, t_k] is
// the command completed after state k-1 (the command source's alignment,
// signals.hpp). A state without an answer splits the run (a gap).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "rcs_ident/signals.hpp"

namespace rcs_ident {

// `robot` as in the robot file (arm2), n joints, dt the control period (s).
RunLog read_candump(const std::string& path, const std::string& dbc_path, const std::string& robot, int n,
                    double dt = 1e-3);

}  // namespace rcs_ident
