/* The controller configuration from the firmware's options (see rcs-fw
 * --help; the table is fw_options.h), the configuration and the gain design
 * built from them, and the figures published on CTRL_CONFIG.
 * Platform-neutral: no file, clock or transport. */
#ifndef FW_SETUP_H
#define FW_SETUP_H

#include <stddef.h>

#include "fw_can.h"
#include "fw_controller.h"
#include "fw_model.h"
#include "fw_options.h"
#include "fw_smc.h"
#include "fw_traj.h"

#define FW_SETUP_MAX_PARAMS 192

/* Reads an excitation file (--trajectory fourier) into tr; a platform without
 * files leaves the hook NULL and refuses the option. */
typedef int (*fw_excitation_loader)(const char *path, const fw_model *m, int cycles, fw_traj *tr, int *is_tension,
                                    char *err, size_t errlen);

typedef struct {
    fw_options opt;
    fw_model model;              /* filled by the caller (robot file) before fw_setup_build */
    fw_ctrl_config cfg;
    fw_ctrl_data data;
    fw_traj exc_tension;         /* tendon robot: the tension series (kind = tension) */
    fw_excitation_loader load_excitation;
    /* what the build found, for a summary */
    const fw_traj *exc;          /* the excitation played, or NULL */
    int exc_is_tension;
    fw_smc_bound bound;          /* SMC: the bound of eq. (13) */
    int delay_ticks;
    double K_feasible, sampled_margin, sampled_limit, phi_min;
    /* CTRL_CONFIG: name = value */
    int pcount;
    const char *pnames[FW_SETUP_MAX_PARAMS];
    double pvalues[FW_SETUP_MAX_PARAMS];
    char pname_store[FW_SETUP_MAX_PARAMS][32];
} fw_setup;

/* The options' defaults (fw_options_defaults). */
void fw_setup_defaults(fw_setup *s);
/* One option (key without "--", '-' or '_'; fw_options_set): a refused value
 * changes nothing; -1 with a one-line message. */
int fw_setup_option(fw_setup *s, const char *key, const char *val, char *err, size_t errlen);
/* The configuration from the options and s->model: s->cfg, s->data
 * initialised, the CTRL_CONFIG figures. -1 with a message. */
int fw_setup_build(fw_setup *s, char *err, size_t errlen);
/* Appends name (name_JOINT for joint > 0) = v to the CTRL_CONFIG figures. */
void fw_setup_param(fw_setup *s, const char *name, int joint, double v);
/* The DBC frame set of the built configuration's robot (after fw_setup_build). */
fw_can_cfg fw_setup_can_config(const fw_setup *s, fw_can_variant variant);

#endif
