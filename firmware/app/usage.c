/* rcs-fw --help: the prose around the option lines of the table (fw_options.c). */
#include "fw_app.h"

void fw_app_usage(FILE *f)
{
    static char lines[16384];
    fw_options_help(lines, sizeof lines, FW_ON_APP);
    fprintf(f,
        "usage: rcs-fw --robot FILE [options]\n"
        "Controller firmware: sliding-mode control (Nguyen, Ha, Nguyen) of the robot in FILE,\n"
        "talking to the plant over LCM (ARM_STATE in; ARM_COMMAND, ARM_SETPOINT, CTRL_STATUS,\n"
        "CTRL_CONFIG out).\n\n"
        "%s"
        "Exit status: 0 run completed without fault, 2 bad arguments or files, 3 fault, 4 LCM error,\n"
        "5 --require-rt and real time not granted.\n", lines);
}
