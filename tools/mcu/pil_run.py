#!/usr/bin/env python3
"""The processor-in-the-loop run: the firmware (controller and CiA 402
master) on the Cortex-M7 in QEMU, the plant and the simulated drives on the
host (pil_plant), joined by the SLCAN link; then the same motion in the host
simulation (`robotenis sim --bus can --log`), and the two compared tick by
tick: tracking (max position error) and peak drive torques within 1 %, the
same number of ticks and CAN frames. Under -icount shift=0 the firmware's
tick figures are instructions: the whole tick with the CiA 402 master and the
SLCAN link, per task, go into the JSON too.

  tools/mcu/pil_run.py HOST_BUILD MCU_BUILD [MOTION [BOARD]]   writes MCU_BUILD/pil[-short].json

MOTION: tabletennis (default: robotenis-pil.elf, the built-in motion) or
short (robotenis-pil-short.elf, tests/vm/motion-short.csv at 2 m/s, 4 g).
Both start at (0, 0, 0.75) m, where pil_plant puts the robot.
"""
import csv
import json
import math
import os
import pathlib
import re
import subprocess
import sys
import tempfile

TOLERANCE = 0.01  # the issue's: within 1 % in max error and peak torque
GOAL_TICK_INSTRUCTIONS = 20000  # the whole-tick budget; a miss is reported, not failed
TIMEOUT_S = 600
ROOT = pathlib.Path(__file__).resolve().parents[2]
MOTIONS = {
    "tabletennis": ("robotenis-pil", "pil", []),
    "short": ("robotenis-pil-short", "pil-short",
              ["--motion", str(ROOT / "tests/vm/motion-short.csv"), "--vmax", "2", "--amax", "39.24"]),
}


def run_pil(host, image, truth_csv):
    sock = os.path.join(tempfile.gettempdir(), f"robotenis-pil-{os.getpid()}.sock")
    plant = subprocess.Popen([str(host / "bin/pil_plant"), sock, str(truth_csv)], stdout=subprocess.PIPE, text=True)
    if plant.stdout.readline().strip() != "ready":
        raise RuntimeError("pil_plant did not start")
    qemu = subprocess.run(["qemu-system-arm", "-M", "mps2-an500", "-display", "none", "-monitor", "none",
                           "-serial", "stdio", "-chardev", f"socket,id=can,path={sock}", "-serial", "chardev:can",
                           "-semihosting-config", "enable=on,target=native",
                           "-icount", "shift=0,align=off,sleep=off", "-kernel", str(image)],
                          stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=TIMEOUT_S)
    plant_out, _ = plant.communicate(timeout=60)
    return qemu.returncode, qemu.stdout + qemu.stderr, plant.returncode, plant_out


def figures(output):
    return {m[1]: int(m[2]) for m in re.finditer(r"^(\w+)=(\d+)$", output, re.M)}


def tasks(output):
    return [{"name": m[1], "instructions_max": int(m[2]), "instructions_mean": int(m[3])}
            for m in re.finditer(r"^task=(\S+) max_ns=(\d+) mean_ns=(\d+)", output, re.M)]


def max_error_mm(ref, rows):
    """The host simulation's measure: |p - p_d| while a segment is flown."""
    err = 0.0
    for r, s in zip(ref, rows):
        if int(r["segment"]) > 0:
            err = max(err, math.dist([float(r[c + "d"]) for c in "xyz"], [float(s[c]) for c in "xyz"]))
    return 1000.0 * err


def peaks(rows):
    return [max(abs(float(r[f"torque{i}"])) for r in rows) for i in (1, 2, 3)]


def compare(ref, pil):
    dp = max((math.dist([float(r[c]) for c in "xyz"], [float(p[c]) for c in "xyz"]) for r, p in zip(ref, pil)),
             default=math.inf)
    e_ref, e_pil = max_error_mm(ref, ref), max_error_mm(ref, pil)
    t_ref, t_pil = peaks(ref), peaks(pil)
    return {
        "ticks_host": len(ref), "ticks_pil": len(pil),
        "max_position_error_mm_host": e_ref, "max_position_error_mm_pil": e_pil,
        "peak_torque_Nm_host": t_ref, "peak_torque_Nm_pil": t_pil,
        "max_position_difference_m": dp,
        "ok": len(ref) == len(pil) and abs(e_pil - e_ref) <= TOLERANCE * e_ref
        and all(abs(a - b) <= TOLERANCE * a for a, b in zip(t_ref, t_pil)),
    }


def main():
    host, mcu = pathlib.Path(sys.argv[1]).resolve(), pathlib.Path(sys.argv[2]).resolve()
    image, name, sim_args = MOTIONS[sys.argv[3] if len(sys.argv) > 3 else "tabletennis"]
    board = sys.argv[4] if len(sys.argv) > 4 else "mps2-an500"
    truth = mcu / f"{name}_truth.csv"
    ref_log, ref_json = mcu / f"{name}_host_log.csv", mcu / f"{name}_host.json"
    rc, fw_out, plant_rc, plant_out = run_pil(host, mcu / board / f"{image}.elf", truth)
    sys.stdout.write(fw_out + plant_out)
    if rc != 0 or plant_rc != 0:
        print(f"pil: the run failed (firmware exit {rc}, plant exit {plant_rc})", file=sys.stderr)
        return 1
    subprocess.run([str(host / "bin/robotenis"), "sim", "--bus", "can", *sim_args, "--log", str(ref_log),
                    "--json", str(ref_json)], check=True, stdout=subprocess.DEVNULL)
    ref = list(csv.DictReader(open(ref_log)))
    pil = list(csv.DictReader(open(truth)))
    result = compare(ref, pil)
    fw, host_summary = figures(fw_out), json.load(open(ref_json))
    result["frames_sent"] = {"host": host_summary.get("bus_frames_sent"), "pil": fw.get("master_frames_sent")}
    result["frames_received"] = {"host": host_summary.get("bus_frames_received"), "pil": fw.get("master_frames_received")}
    result["missed_tpdo_pil"] = fw.get("master_missed_tpdo")
    result["tick_instructions_max"] = fw.get("tick_ns_max")
    result["tick_instructions_mean"] = fw.get("tick_ns_mean")
    result["tasks"] = tasks(fw_out)
    result["stack_high_water_bytes"] = fw.get("stack_high_water_bytes")
    result["goals"] = {"tick_instructions_max_below_20000": (fw.get("tick_ns_max") or 0) < GOAL_TICK_INSTRUCTIONS}
    if not result["goals"]["tick_instructions_max_below_20000"]:
        print(f"pil: goal missed: tick {fw.get('tick_ns_max')} instructions, {GOAL_TICK_INSTRUCTIONS} allowed")
    result["ok"] = result["ok"] and result["frames_sent"]["host"] == result["frames_sent"]["pil"] \
        and result["frames_received"]["host"] == result["frames_received"]["pil"]
    (mcu / f"{name}.json").write_text(json.dumps(result, indent=2) + "\n")
    print(f"pil: {result['ticks_pil']} ticks; max position error {result['max_position_error_mm_pil']:.6f} mm "
          f"(host {result['max_position_error_mm_host']:.6f} mm); peak torques "
          f"{', '.join(f'{t:.2f}' for t in result['peak_torque_Nm_pil'])} N m; max difference from the host's "
          f"plant {result['max_position_difference_m']:.2e} m; tick {result['tick_instructions_max']} instructions max, "
          f"{result['tick_instructions_mean']} mean -> {mcu / (name + '.json')}")
    return 0 if result["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
