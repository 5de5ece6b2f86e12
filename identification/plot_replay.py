"""Plots a report of `rcs-ident validate` (PREFIX.json): per joint, the q error
(replay - log) and tau of each plant's replay against the logged run.
Usage: /usr/bin/python3 identification/plot_replay.py PREFIX.json OUT.png"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(argv):
    if len(argv) != 3:
        print(__doc__.strip().splitlines()[-1], file=sys.stderr)
        return 2
    try:
        rep = json.loads(open(argv[1]).read())
        plants = rep["plants"]
        n = len(plants[0]["q_rms_rad"])
    except (OSError, ValueError, KeyError, IndexError) as e:
        print(f"plot_replay: {argv[1]}: not a validate report ({e})", file=sys.stderr)
        return 1
    fig, ax = plt.subplots(2, n, figsize=(6 * n, 6), squeeze=False)
    for j in range(n):
        k = j + 1
        t = plants[0]["t_s"]
        ax[1][j].plot(t, plants[0][f"tau_log_{k}"], "k", lw=1.5, label="logged run")
        for pl in plants:
            dq = [a - b for a, b in zip(pl[f"q_replay_{k}"], pl[f"q_log_{k}"])]
            ax[0][j].plot(pl["t_s"], dq, lw=0.8, label=f"{pl['name']} (RMS {pl['q_rms_rad'][j]:.2g} rad)")
            ax[1][j].plot(pl["t_s"], pl[f"tau_replay_{k}"], lw=0.8, label=f"{pl['name']} (RMS err {pl['tau_rms_nm'][j]:.2g} N m)")
        ax[0][j].set_title(f"joint {k}: q replay - q logged (rad)")
        ax[1][j].set_title(f"joint {k}: tau (N m)")
        ax[1][j].set_xlabel("t (s)")
        for a in ax[:, j]:
            a.legend(fontsize=7)
            a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(argv[2], dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
