/* Fills a core fw_model from a robot file (the one parameter source shared
 * with the simulator and the identification tool). */
#ifndef FW_ROBOT_LOAD_H
#define FW_ROBOT_LOAD_H

#include <stddef.h>

#include "fw_model.h"
#include "param_file.h"

int fw_robot_from_pf(fw_pf *pf, fw_model *m, char *err, size_t errlen);
/* The robot file's text (name: for messages) into *m; kept for fw_robot_pose. */
int fw_robot_parse(const char *name, const char *text, size_t len, fw_model *m, char *err, size_t errlen);
/* The robot file last parsed (fw_robot_parse, fw_robot_load): fw_robot_pose reads it. */
fw_pf *fw_robot_file(void);
/* Reads the file (POSIX: firmware/app/param_load.c) and parses it. */
int fw_robot_load(const char *path, fw_model *m, char *err, size_t errlen);
/* A named pose (`pose_NAME` in the robot file last loaded): 0, or -1 if absent. */
int fw_robot_pose(const char *name, int n, double *q);

#endif
