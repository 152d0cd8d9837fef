#!/usr/bin/python3
"""The torque curves of `robotenis verify --mujoco --plot DIR`, in the manner of the paper's Figs. 4 and 5.

    plot_verify.py CURVES.csv OUT.png [TITLE]

CURVES.csv: t, tau_mujoco1..3, tau_full1..3, tau_lumped1..3, tau_massless1..3 (N m, joint side).
One row of panels per arm: the torques of MuJoCo and of the three models (left),
each model's difference from MuJoCo (right). Run it with Debian's /usr/bin/python3
(python3-matplotlib, python3-numpy).
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

MODELS = (("full", "tab:blue", "-"), ("lumped", "tab:orange", "--"), ("massless", "tab:red", ":"))


def fail(msg):
    print(f"plot_verify.py: error: {msg}", file=sys.stderr)
    sys.exit(2)


def main(argv):
    if len(argv) not in (3, 4):
        fail("usage: plot_verify.py CURVES.csv OUT.png [TITLE]")
    try:
        data = np.genfromtxt(argv[1], delimiter=",", names=True)
    except OSError as e:
        fail(f"cannot read '{argv[1]}': {e}")
    if data.size == 0 or "tau_mujoco1" not in data.dtype.names:
        fail(f"'{argv[1]}' is not a robotenis verify curve file")
    title = argv[3] if len(argv) == 4 else argv[1]
    t = data["t"]
    fig, axes = plt.subplots(3, 2, figsize=(12, 9), sharex=True)
    for arm in range(3):
        ref = data[f"tau_mujoco{arm + 1}"]
        left, right = axes[arm]
        left.plot(t, ref, color="black", linewidth=2.5, label="MuJoCo")
        for name, color, style in MODELS:
            tau = data[f"tau_{name}{arm + 1}"]
            left.plot(t, tau, color=color, linestyle=style, label=name)
            right.plot(t, tau - ref, color=color, linestyle=style, label=name)
        left.set_ylabel(f"tau {arm + 1} [N m]")
        right.set_ylabel(f"model - MuJoCo {arm + 1} [N m]")
        left.grid(True)
        right.grid(True)
    axes[0][0].legend(loc="best")
    axes[0][1].legend(loc="best")
    axes[2][0].set_xlabel("t [s]")
    axes[2][1].set_xlabel("t [s]")
    fig.suptitle(f"Actuator torques against MuJoCo: {title}")
    fig.tight_layout()
    fig.savefig(argv[2], dpi=100)
    print(argv[2])


if __name__ == "__main__":
    main(sys.argv)
