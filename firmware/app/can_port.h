/* SocketCAN side of the firmware app: the state/command port over a raw CAN
 * socket (AF_CAN, CAN_RAW; CAN_RAW_FD_FRAMES for CAN FD), non-blocking, with
 * kernel receive filters for the robot's state IDs. Frames are those of
 * firmware/can/rcs.dbc, coded by the allocation-free core codec (fw_can.h).
 * Status, setpoint and config still go out on LCM (lcm_port.h). */
#ifndef FW_CAN_PORT_H
#define FW_CAN_PORT_H

#include <stddef.h>

#include "fw_can.h"
#include "port.h"

/* Opens iface (e.g. vcan0, can0); 0, or -1 with a reason in err. */
int fw_can_port_open(const char *iface, const fw_can_cfg *cfg, fw_port *port, char *err, size_t errlen);

#endif
