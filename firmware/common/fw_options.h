/* The firmware's options: the struct they fill and the one table that
 * declares them (name, kind, field, range, default, platforms, help). The
 * table drives the parser (rcs-fw's command line and --config file, the
 * image's boot message), the defaults, rcs-fw --help and which options
 * rcs-mcu hands to the image. Platform-neutral and allocation-free. */
#ifndef FW_OPTIONS_H
#define FW_OPTIONS_H

#include <stddef.h>

#include "fw_model.h"

enum { GAIN_PAPER = 0, GAIN_FEASIBLE = 1, GAIN_VALUE = 2 };

typedef struct {
    char robot[256];
    char controller[32];
    double alpha, C[FW_MAX_JOINTS], Phi[FW_MAX_JOINTS], KI[FW_MAX_JOINTS];
    int nC, nPhi, nKI;
    double kp[FW_MAX_JOINTS], kd[FW_MAX_JOINTS];
    int nkp, nkd;
    double ki_out;                   /* tendon_ctc: integral gain of eq. (7) */
    int output;                      /* tendon_ctc: FW_TENDON_GAMMA or joint index */
    double f_min_n, f_max_n, pin_ms, e_max_deg;
    double tensions[FW_MAX_JOINTS];  /* tendon_open_loop */
    int ntensions;
    char traj[16];
    char excitation[256];            /* --trajectory fourier: the .exc file */
    int cycles;                      /* periods of the excitation played */
    int duration_set;
    char from_pose[32], to_pose[32];
    int gain_mode;
    double K_value;
    double D_bound;
    int D_set;
    double from[FW_MAX_JOINTS], to[FW_MAX_JOINTS];
    int nfrom, nto, from_xy, to_xy, elbow_positive;
    double tf_s;
    char clock[16];
    double duration_s;
    int stale_ticks;
    int delay_ticks;                 /* -1: by clock (0 lockstep, 1 realtime) */
    double wait_state_s;
    double lockstep_timeout_s;
    int spin_us;
    int period_us;
    char lcm_url[256];
    char transport[8], iface[32], can_variant[8];
    int quiet;
    /* faults and limits (fw_limits.h) */
    int arm_ticks;
    double joint_margin_rad, velocity_margin, torque_limit_ms;
    double tau_rate[FW_MAX_JOINTS];
    int ntau_rate;                   /* 0: the default */
    int link_window_ticks;
    double link_quality_min;
    int overrun_budget;              /* -2: by thread (FW_DEFAULT_OVERRUN_BUDGET under SCHED_FIFO, else off) */
    int frozen_ticks;
    double frozen_motion_rad;
    int safe_ramp_ticks;
    double safe_damping[FW_MAX_JOINTS];
    int nsafe_damping;               /* 0: the robot's default */
    /* real time */
    int rt, require_rt, rt_priority, cpu;
    double inject_compute_us;        /* test hook: busy time added to every tick */
    char timing_out[256];            /* --timing-out FILE: the histograms as JSON at exit */
} fw_options;

typedef enum {
    FW_OPT_FLAG,      /* int 0/1: no value on a command line; 1/0, true/false, yes/no in a file */
    FW_OPT_STRING,    /* char[size]: lo to size-1 characters */
    FW_OPT_WORD,      /* char[size]: one of choices */
    FW_OPT_ENUM,      /* int: the index of one of choices */
    FW_OPT_NUMBER,    /* double in the range */
    FW_OPT_INT,       /* int: an integer in [lo, hi] */
    FW_OPT_LIST,      /* double[FW_MAX_JOINTS], count at count: 1..FW_MAX_JOINTS numbers in the range */
    FW_OPT_FILE       /* no field: a file of options, read by the platform (rcs-fw --config) */
} fw_option_kind;

/* Which programs take an option: rcs-fw, the image (rcs-mcu hands it on),
 * rcs-mcu for its own side (kept, not handed on). */
enum { FW_ON_APP = 1, FW_ON_IMAGE = 2, FW_ON_BRIDGE = 4 };
#define FW_ON_ALL (FW_ON_APP | FW_ON_IMAGE)
#define FW_ON_HOST (FW_ON_APP | FW_ON_BRIDGE)

/* Range of a NUMBER or LIST (INT: always closed): lo <= x (x > lo with
 * FW_LO_OPEN); x <= hi when FW_HI is set. */
enum { FW_LO = 1, FW_LO_OPEN = 2, FW_HI = 4 };

/* A value parsed, before it is stored (so a refused value stores nothing). */
typedef struct {
    double v[FW_MAX_JOINTS];
    int count;                       /* numbers in v */
    int index;                       /* WORD/ENUM: the choice; FLAG: 0/1; custom: a mode */
    const char *text;                /* STRING/WORD: the value */
} fw_option_value;

typedef struct fw_option fw_option;
/* 0 when val is accepted into *out, else -1 with what was expected ("expected ...") in what. */
typedef int (*fw_option_parse)(const fw_option *row, const char *val, fw_option_value *out, char *what, size_t len);
typedef void (*fw_option_store)(const fw_option *row, const fw_option_value *v, fw_options *o);

struct fw_option {
    const char *name;                /* the long name, words joined by '-' ('_' in a file) */
    const char *alias;               /* a second name, or NULL */
    fw_option_kind kind;
    unsigned on;                     /* FW_ON_* */
    int section;                     /* the --help section */
    size_t field, size;              /* offsetof and sizeof the field in fw_options */
    size_t count;                    /* LIST: offsetof its count (int) */
    size_t given;                    /* offsetof an int set to 1 when the option is given, or 0 */
    unsigned range;                  /* FW_LO, FW_LO_OPEN, FW_HI */
    double lo, hi;                   /* STRING: lo is the shortest length */
    const char *const *choices;      /* WORD/ENUM: NULL-terminated */
    const char *def;                 /* the default as typed (parsed by this row), or NULL */
    int unset;                       /* INT without def: the field's value when not given */
    fw_option_parse parse;           /* NULL: by kind */
    fw_option_store store;           /* NULL: by kind */
    const char *value;               /* --help: the value's placeholder (NULL: WORD/ENUM's choices) */
    const char *help;                /* --help: one line (wrapped), without the default */
};

extern const fw_option fw_option_table[];
extern const int fw_option_count;

/* The row named key ('-' and '_' alike, either name of the row), or NULL. */
const fw_option *fw_option_find(const char *key);
/* Names equal with '-' and '_' taken as the same character. */
int fw_option_name_eq(const char *a, const char *b);

/* Every field its default (zero where the table gives none). */
void fw_options_defaults(fw_options *o);
/* One option: key (without "--") and its value. The value is parsed and
 * range-checked first and stored only when accepted: a refused value leaves
 * *o unchanged. -1 with a one-line message. */
int fw_options_set(fw_options *o, const char *key, const char *val, char *err, size_t errlen);

/* The option lines of --help for the rows on any of the platforms `on`, by
 * section, into buf (always terminated); returns the length of the whole
 * text, as snprintf does. Builds with FW_OPTIONS_NO_HELP carry no help text
 * (the image) and write "". */
size_t fw_options_help(char *buf, size_t cap, unsigned on);

#endif
