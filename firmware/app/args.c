/* rcs-fw's command line: a --config file first (the same options: numbers,
 * [lists] or words), the rest overriding it, each through the option table
 * (fw_options.h); then the robot file and the configuration. Shared by rcs-fw
 * and rcs-batch, which build the firmware from the same arguments. */
#include <stdio.h>
#include <string.h>

#include "fw_app.h"
#include "param_file.h"
#include "robot_load.h"

static fw_pf g_config_pf;

/* A config file holds the same options: numbers, [lists] or words. */
static int load_config(fw_setup *s, const char *path, char *err, size_t errlen)
{
    if (fw_pf_load(&g_config_pf, path, err, errlen)) return -1;
    for (int i = 0; i < g_config_pf.count; ++i) {
        const fw_pf_entry *e = &g_config_pf.e[i];
        char val[200] = "", what[256];
        if (e->is_string) snprintf(val, sizeof val, "%s", e->str);
        else
            for (int k = 0; k < e->count; ++k) {
                size_t len = strlen(val);
                snprintf(val + len, sizeof val - len, "%s%.17g", k ? "," : "", e->v[k]);
            }
        if (fw_setup_option(s, e->key, val, what, sizeof what)) {   /* a `config` key: they do not nest */
            snprintf(err, errlen, "%s:%d: %s", path, e->line, what);
            return -1;
        }
    }
    return 0;
}

/* Whether arg is --NAME of a row of the option table of the given kind. */
static int is_kind(const char *arg, fw_option_kind kind)
{
    const fw_option *row = !strncmp(arg, "--", 2) ? fw_option_find(arg + 2) : NULL;
    return row && row->kind == kind;
}

/* The command line (a --config file first, the rest overrides it; flags take
 * no value); 1 after --help, -1 with a message in err. */
int fw_app_parse_args(fw_setup *s, int argc, char **argv, char *err, size_t errlen)
{
    for (int i = 1; i < argc; ++i) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) return 1;
        if (is_kind(argv[i], FW_OPT_FILE)) {
            if (i + 1 >= argc) { snprintf(err, errlen, "%s needs a FILE", argv[i]); return -1; }
            if (load_config(s, argv[++i], err, errlen)) return -1;
        }
    }
    for (int i = 1; i < argc; ++i) {
        if (strncmp(argv[i], "--", 2) != 0) { snprintf(err, errlen, "unexpected argument '%s' (see --help)", argv[i]); return -1; }
        const char *key = argv[i] + 2;
        if (is_kind(argv[i], FW_OPT_FILE)) { ++i; continue; }
        const char *val = is_kind(argv[i], FW_OPT_FLAG) ? "1" : i + 1 < argc ? argv[++i] : NULL;
        if (!val) { snprintf(err, errlen, "--%s needs a value", key); return -1; }
        if (fw_setup_option(s, key, val, err, errlen)) return -1;
    }
    return 0;
}

/* The robot file, then the configuration from the options. */
int fw_app_setup(fw_setup *s, char *err, size_t errlen)
{
    if (!s->opt.robot[0]) { snprintf(err, errlen, "--robot FILE is required (see --help)"); return -1; }
    if (fw_robot_load(s->opt.robot, &s->model, err, errlen)) return -1;
    return fw_setup_build(s, err, errlen);
}
