#!/usr/bin/python3
"""Figures of a RoboTenis simulation run, in the manner of the paper's Figs. 4-8.

    plot_run.py LOG.csv OUTDIR              figures of one run (the log of `robotenis sim --log`)
    plot_run.py --compare SUMMARY.json OUTDIR  the controller comparison (`robotenis sim --compare --json`)
    plot_run.py --targets LOG.csv TARGETS.csv SUMMARY.json OUTDIR
                                            a target stream (`robotenis sim --targets --plots`)

Run it with Debian's /usr/bin/python3 (python3-matplotlib, python3-numpy).
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

RUNNING = 2  # ControllerState::kRunning


def fail(msg):
    print(f"plot_run.py: error: {msg}", file=sys.stderr)
    sys.exit(2)


def load_log(path):
    try:
        data = np.genfromtxt(path, delimiter=",", names=True)
    except OSError as e:
        fail(f"cannot read log '{path}': {e}")
    if data.size == 0 or "xd" not in data.dtype.names:
        fail(f"'{path}' is not a robotenis sim log")
    return data


def save(fig, outdir, name):
    path = os.path.join(outdir, name)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f"  {path}")


def plot_run(log_path, outdir):
    d = load_log(log_path)
    fly = (d["state"] == RUNNING) & (d["segment"] > 0)
    if not fly.any():
        fail("the log holds no tick of a flown motion")
    t = d["motion_t"][fly]
    xyz = np.stack([d["x"], d["y"], d["z"]], axis=1)[fly]
    xyzd = np.stack([d["xd"], d["yd"], d["zd"]], axis=1)[fly]

    fig, ax = plt.subplots(figsize=(8, 4.5))
    for k, name in enumerate("xyz"):
        ax.plot(t, 1000 * xyzd[:, k], "--", lw=1, label=f"{name} desired")
        ax.plot(t, 1000 * xyz[:, k], lw=1, label=f"{name} actual")
    ax.set(xlabel="time [s]", ylabel="position [mm]", title="End-effector position (paper Fig. 6)")
    ax.legend(ncol=3, fontsize=8)
    ax.grid(alpha=0.3)
    save(fig, outdir, "position.png")

    err = 1000 * (xyz - xyzd)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for k, name in enumerate("xyz"):
        ax.plot(t, err[:, k], lw=1, label=f"e{name}")
    ax.plot(t, np.linalg.norm(err, axis=1), "k", lw=1.2, label="|e|")
    ax.set(xlabel="time [s]", ylabel="error [mm]", title=f"Position error (paper Fig. 7): max {np.abs(np.linalg.norm(err, axis=1)).max():.3f} mm")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    save(fig, outdir, "position_error.png")

    v = np.stack([d["vx"], d["vy"], d["vz"]], axis=1)[fly]
    a = np.stack([d["ax"], d["ay"], d["az"]], axis=1)[fly]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ax1.plot(t, np.linalg.norm(v, axis=1), lw=1)
    ax1.set(ylabel="speed [m/s]", title="End-effector speed (paper Fig. 8) and acceleration")
    ax1.grid(alpha=0.3)
    ax2.plot(t, np.linalg.norm(a, axis=1) / 9.80665, lw=1, color="tab:red")
    ax2.set(xlabel="time [s]", ylabel="acceleration [g]")
    ax2.grid(alpha=0.3)
    save(fig, outdir, "speed.png")

    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for k, ax in enumerate(axes):
        ax.plot(t, d[f"torque{k + 1}"][fly], lw=1, label="drive torque")
        ax.plot(t, d[f"tau_d{k + 1}"][fly], "--", lw=0.8, label="feed-forward tau_d")
        ax.set(ylabel=f"arm {k + 1} [N m]")
        ax.grid(alpha=0.3)
    axes[0].set_title("Drive torques and the inverse-dynamics feed-forward (paper Figs. 4-5)")
    axes[0].legend(ncol=2, fontsize=8)
    axes[-1].set(xlabel="time [s]")
    save(fig, outdir, "torques.png")


def plot_compare(json_path, outdir):
    try:
        with open(json_path) as f:
            runs = json.load(f)
    except (OSError, ValueError) as e:
        fail(f"cannot read comparison '{json_path}': {e}")
    if not isinstance(runs, list) or not runs:
        fail(f"'{json_path}' is not a list of summaries (robotenis sim --compare --json)")
    labels = [f"{r['control']}\n{r['model']}" for r in runs]
    mx = [r["max_position_error_mm"] for r in runs]
    rms = [r["rms_position_error_mm"] for r in runs]
    x = np.arange(len(runs))
    fig, ax = plt.subplots(figsize=(9, 4.5))
    ax.bar(x - 0.2, mx, 0.4, label="max error")
    ax.bar(x + 0.2, rms, 0.4, label="rms error")
    ax.set_xticks(x, labels, fontsize=8)
    ax.set_yscale("log")
    ax.set(ylabel="position error [mm]", title="Controller comparison on the table-tennis motion")
    ax.legend()
    ax.grid(alpha=0.3, axis="y")
    save(fig, outdir, "comparison.png")


def load_targets(path):
    rows = []
    try:
        with open(path) as f:
            lines = [ln.strip() for ln in f if ln.strip() and not ln.strip().startswith("#")]
    except OSError as e:
        fail(f"cannot read targets '{path}': {e}")
    for ln in lines[1:]:  # after the header t_send,x,y,z,t_arrive,vx,vy,vz
        rows.append([float(x) for x in ln.split(",")])
    return np.array(rows).reshape(-1, 8)


def plot_targets(log_path, targets_path, json_path, outdir):
    d = load_log(log_path)
    tg = load_targets(targets_path)
    try:
        with open(json_path) as f:
            outcomes = json.load(f)["targets"]
    except (OSError, ValueError, KeyError) as e:
        fail(f"cannot read the targets of '{json_path}': {e}")
    live = (d["state"] == RUNNING) & (d["motion_t"] > 0)
    if not live.any():
        fail("the log holds no tick of the target mode")
    t = d["motion_t"][live]
    colours = {"met": "tab:green", "superseded": "tab:gray", "rejected": "tab:red"}
    fig, axes = plt.subplots(3, 1, figsize=(9, 7.5), sharex=True)
    for k, (ax, name) in enumerate(zip(axes, "xyz")):
        ax.plot(t, 1000 * d[f"{name}d"][live], "--", lw=1, label="desired")
        ax.plot(t, 1000 * d[name][live], lw=0.8, label="actual (plant)")
        for row, o in zip(tg, outcomes):
            ax.plot(row[4], 1000 * row[1 + k], "o", ms=5, mfc="none" if o["status"] != "met" else colours["met"],
                    mec=colours.get(o["status"], "k"))
        ax.set(ylabel=f"{name} [mm]")
        ax.grid(alpha=0.3)
    axes[0].set_title("Target stream: desired and actual path, targets at their arrival times "
                      "(filled: met; grey: superseded; red: rejected)", fontsize=9)
    axes[0].legend(ncol=2, fontsize=8)
    axes[-1].set(xlabel="motion clock [s]")
    save(fig, outdir, "targets.png")

    met = [(i + 1, o) for i, o in enumerate(outcomes) if o["status"] == "met"]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9, 3.8))
    ax1.bar([str(i) for i, _ in met], [o["arrival_position_error_mm"] for _, o in met], color="tab:green")
    ax1.set(xlabel="target (its number in the stream)", ylabel="arrival position error [mm]")
    ax1.grid(alpha=0.3, axis="y")
    ax2.bar([str(i) for i, _ in met], [1000 * o["arrival_velocity_error_mps"] for _, o in met], color="tab:blue")
    ax2.set(xlabel="target (its number in the stream)", ylabel="arrival velocity error [mm/s]")
    ax2.grid(alpha=0.3, axis="y")
    fig.suptitle("Met targets: the simulated robot at t_arrive against the target", fontsize=10)
    save(fig, outdir, "targets_error.png")


def main(argv):
    if len(argv) == 6 and argv[1] == "--targets":
        os.makedirs(argv[5], exist_ok=True)
        plot_targets(argv[2], argv[3], argv[4], argv[5])
        return
    if len(argv) == 4 and argv[1] == "--compare":
        os.makedirs(argv[3], exist_ok=True)
        plot_compare(argv[2], argv[3])
    elif len(argv) == 3:
        os.makedirs(argv[2], exist_ok=True)
        plot_run(argv[1], argv[2])
    else:
        fail("usage: plot_run.py LOG.csv OUTDIR | plot_run.py --compare SUMMARY.json OUTDIR | "
             "plot_run.py --targets LOG.csv TARGETS.csv SUMMARY.json OUTDIR")


if __name__ == "__main__":
    main(sys.argv)
