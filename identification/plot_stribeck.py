"""Plots a report of `rcs-ident identify --friction stribeck` (PREFIX.json):
per joint the measured friction torque of each sweep plateau against the
fitted curve f_v v + (F_c + (F_s - F_c) exp(-(v/v_str)^2)) tanh(v/v_s).
Usage: /usr/bin/python3 identification/plot_stribeck.py PREFIX.json OUT.png"""
import json
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def curve(j, vs, v):
    x = v / j["vstr"]
    return j["fv"] * v + (j["fc"] + (j["fs"] - j["fc"]) * math.exp(-x * x)) * math.tanh(v / vs)


def main(argv):
    if len(argv) != 3:
        print(__doc__.strip().splitlines()[-1], file=sys.stderr)
        return 2
    try:
        rep = json.loads(open(argv[1]).read())
        joints, vs = rep["joints"], rep["coulomb_vel_scale_rad_s"]
    except (OSError, ValueError, KeyError) as e:
        print(f"plot_stribeck: {argv[1]}: not a Stribeck report ({e})", file=sys.stderr)
        return 1
    fig, ax = plt.subplots(1, len(joints), figsize=(6 * len(joints), 4.5), squeeze=False)
    for k, j in enumerate(joints):
        a = ax[0][k]
        vmax = max(abs(v) for v in j["v_rad_s"])
        grid = [vmax * (i / 400.0) ** 2 for i in range(1, 401)]
        grid = [-g for g in reversed(grid)] + grid
        a.plot(grid, [curve(j, vs, v) for v in grid], "C0", label=(
            f"fit: f_v {j['fv']:.4g}, F_c {j['fc']:.4g}, F_s {j['fs']:.4g}, v_str {j['vstr']:.3g}"))
        a.plot(j["v_rad_s"], j["tau_friction_nm"], "kx", label="measured (sweep plateaus)")
        a.set_xscale("symlog", linthresh=0.02)
        a.set_xlabel("v (rad/s)")
        a.set_ylabel("friction torque (N m)")
        a.set_title(f"joint {k + 1}")
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(argv[2], dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
