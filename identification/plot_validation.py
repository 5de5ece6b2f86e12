#!/usr/bin/python3
"""Plot of the validation in an rcs-ident JSON report: measured vs predicted
joint torque on the held-out log, one panel per joint, with the RMS error.

    /usr/bin/python3 identification/plot_validation.py REPORT.json OUT.png
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(argv):
    if len(argv) != 3:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    try:
        with open(argv[1]) as f:
            report = json.load(f)
    except (OSError, ValueError) as e:
        print(f"plot_validation: {argv[1]}: {e}", file=sys.stderr)
        return 1
    v = report.get("validation")
    if not v:
        print(f"plot_validation: {argv[1]} has no validation (run rcs-ident identify with --validate LOG)",
              file=sys.stderr)
        return 1
    t, meas, pred = v["t_s"], v["tau_measured_nm"], v["tau_predicted_nm"]
    n = len(meas)
    fig, axes = plt.subplots(n, 1, figsize=(9, 1.9 * n + 0.6), sharex=True, squeeze=False)
    for j in range(n):
        ax = axes[j][0]
        ax.plot(t, meas[j], lw=1.0, label="measured (filtered)")
        ax.plot(t, pred[j], lw=1.0, ls="--", label="predicted")
        ax.set_ylabel(f"tau{j + 1} (N m)")
        ax.set_title(f"joint {j + 1}: RMS error {v['rms_error_nm'][j]:.4g} N m "
                     f"({100 * v['rel_error'][j]:.2f}% of {v['rms_measured_nm'][j]:.4g})", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8, loc="upper right")
    axes[-1][0].set_xlabel("t (s)")
    fig.suptitle(f"{report['robot']}: validation on {v['log']} (mode {report['mode']})", fontsize=10)
    fig.tight_layout()
    fig.savefig(argv[2], dpi=110)
    print(argv[2])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
