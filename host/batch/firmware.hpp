// The firmware's POSIX app (firmware/app, C) as rcs-batch includes it.
#pragma once

extern "C" {
#include "excitation_load.h"
#include "fw_app.h"
#include "lcm_port.h"
}
