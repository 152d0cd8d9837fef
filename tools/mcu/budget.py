#!/usr/bin/env python3
"""The MCU budgets: runs robotenis-fw.elf on QEMU's mps2-an500 with
-icount shift=0 (one instruction is one nanosecond of virtual time, so the
image's clock counts instructions), reads the figures it prints, adds the
footprint from arm-none-eabi-size, the largest stack frames from the
compiler's -fstack-usage files and the worst stack path of each root
(stack_usage.py: the start-up, the tick interrupt), and writes budget.json.

  tools/mcu/budget.py MCU_BUILD [BOARD]     writes MCU_BUILD/budget.json

Exits 1 when the run fails (motion not flown, an overrun, the stack
exhausted); goals missed are reported in the JSON and on stdout, not as a
failure."""
import json
import pathlib
import re
import subprocess
import sys

import stack_usage

ROOT = pathlib.Path(__file__).resolve().parents[2]
GOAL_TICK_INSTRUCTIONS = 20_000
GOAL_RAM_BYTES = 64 * 1024
GOAL_FLASH_BYTES = 256 * 1024
CLOCK_HZ_AT_TARGET = 480e6  # STM32H743 at 480 MHz
ASSUMED_IPC = 1.0           # instructions per cycle assumed to turn instructions into time
FLASH_SECTIONS = (".isr_vector", ".text", ".rodata", ".ARM.extab", ".ARM.exidx", ".preinit_array",
                  ".init_array", ".data")
RAM_SECTIONS = (".data", ".bss", ".stack")
STATE_DONE = 3  # ControllerState::kDone


def run_image(elf):
    r = subprocess.run([str(ROOT / "tools/mcu/run_qemu.sh"), "--icount", str(elf), "300"],
                       capture_output=True, text=True)
    return r.returncode, r.stdout + r.stderr


def parse(output):
    figures, tasks = {}, []
    for line in output.splitlines():
        m = re.match(r"task=(\S+) max_ns=(\d+) mean_ns=(\d+) failures=(\d+)", line)
        if m:
            tasks.append({"name": m[1], "instructions_max": int(m[2]), "instructions_mean": int(m[3]),
                          "failures": int(m[4])})
            continue
        m = re.match(r"(\w+)=(\d+)$", line)
        if m:
            figures[m[1]] = int(m[2])
    return figures, tasks


def sections(elf):
    out = subprocess.run(["arm-none-eabi-size", "-A", str(elf)], capture_output=True, text=True,
                         check=True).stdout
    sizes = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[1].isdigit():
            sizes[parts[0]] = int(parts[1])
    return sizes


def largest_frames(build, count=5):
    frames = []
    for su in build.rglob("*.su"):
        for line in su.read_text().splitlines():
            m = re.match(r"^(.*?):\d+:\d+:(.*)\t(\d+)\t(\S+)$", line)
            if m:
                frames.append({"function": m[2], "bytes": int(m[3]), "kind": m[4],
                               "file": pathlib.Path(m[1]).name})
    unique = {(f["file"], f["function"]): f for f in frames}
    return sorted(unique.values(), key=lambda f: -f["bytes"])[:count]


def stack_paths(build, board):
    """The static worst paths (tools/mcu/stack_usage.py): their bytes per root and the
    chain of frames. An analysis that fails (an indirect call not in its table, recursion)
    leaves the figures at 0 with its errors; the mcu_stack_usage test fails on them."""
    try:
        r = stack_usage.analyse_image(build, board)
    except (stack_usage.AnalysisError, subprocess.CalledProcessError, OSError) as e:
        r = {"roots": {}, "errors": [str(e)]}
    roots = r["roots"]
    out = {f"stack_worst_path_{root}_bytes": roots[root]["bytes"] if root in roots else 0
           for root in ("startup", "tick")}
    out["stack_worst_paths"] = {
        root: {"bytes": v["bytes"],
               "below": [{"function": p["function"], "bytes": p["frame_bytes"]} for p in v["preempted"]],
               "exception_frame_bytes": v["exception_frame_bytes"],
               "path": [{"function": p["function"], "bytes": p["frame_bytes"], "kind": p["kind"]} for p in v["path"]]}
        for root, v in roots.items()}
    out["stack_exception_frame"] = r.get("exception_frame", "")
    out["stack_analysis_errors"] = r["errors"]
    return out


def largest_ram_objects(elf, count=6):
    out = subprocess.run(["arm-none-eabi-nm", "-C", "--size-sort", "-S", str(elf)], capture_output=True,
                         text=True, check=True).stdout
    objects = []
    for line in out.splitlines():
        parts = line.split(maxsplit=3)
        if len(parts) == 4 and parts[2] in "bBdD":
            objects.append({"symbol": parts[3], "bytes": int(parts[1], 16)})
    return sorted(objects, key=lambda o: -o["bytes"])[:count]


def main():
    build = pathlib.Path(sys.argv[1]).resolve()
    board = sys.argv[2] if len(sys.argv) > 2 else "mps2-an500"
    elf = build / board / "robotenis-fw.elf"
    rc, output = run_image(elf)
    sys.stdout.write(output)
    figures, tasks = parse(output)
    sizes = sections(elf)
    flash = sum(sizes.get(s, 0) for s in FLASH_SECTIONS)
    ram = sum(sizes.get(s, 0) for s in RAM_SECTIONS)
    tick_max = figures.get("tick_ns_max", 0)
    budget = {
        "board": board,
        "image": str(elf.relative_to(build.parent) if build.parent in elf.parents else elf),
        "qemu": "-M mps2-an500 -icount shift=0,align=off,sleep=off (1 instruction = 1 ns)",
        "motion": "tools/data/motion-tabletennis.csv, 4 m/s, 10 g",
        "ticks": figures.get("ticks", 0),
        "tick_instructions_max": tick_max,
        "tick_instructions_mean": figures.get("tick_ns_mean", 0),
        "tick_instructions_min": figures.get("tick_ns_min", 0),
        "clock_resolution_instructions": figures.get("clock_resolution_ns", 0),
        "clock_calibration": {"instructions": figures.get("calibration_instructions", 0),
                              "measured": figures.get("calibration_ns", 0)},
        "tasks": tasks,
        "stack_high_water_bytes": figures.get("stack_high_water_bytes", 0),
        "setup_stack_high_water_bytes": figures.get("setup_stack_high_water_bytes", 0),
        "tick_stack_high_water_bytes": figures.get("tick_stack_high_water_bytes", 0),
        "stack_size_bytes": figures.get("stack_size_bytes", 0),
        "largest_stack_frames": largest_frames(build),
        "flash_bytes": flash,
        "ram_bytes": ram,
        "sections": sizes,
        "largest_ram_objects": largest_ram_objects(elf),
        "overruns": figures.get("overruns", -1),
        "tracking_error_max_urad": figures.get("tracking_error_max_urad", -1),
        "tick_us_at_480MHz": round(tick_max / ASSUMED_IPC / CLOCK_HZ_AT_TARGET * 1e6, 2),
        "assumed_instructions_per_cycle": ASSUMED_IPC,
        "goals": {
            "tick_instructions_max_below_20000": tick_max < GOAL_TICK_INSTRUCTIONS,
            "ram_below_64KiB": ram < GOAL_RAM_BYTES,
            "flash_below_256KiB": flash < GOAL_FLASH_BYTES,
        },
    }
    budget.update(stack_paths(build, board))
    budget["goals"]["stack_worst_paths_fit"] = bool(budget["stack_worst_paths"]) and all(
        b <= budget["stack_size_bytes"] for b in (budget["stack_worst_path_startup_bytes"],
                                                  budget["stack_worst_path_tick_bytes"]))
    (build / "budget.json").write_text(json.dumps(budget, indent=2) + "\n")
    print(f"budget: tick {tick_max} instructions max, {budget['tick_instructions_mean']} mean; "
          f"stack {budget['stack_high_water_bytes']} B (worst paths: start-up "
          f"{budget['stack_worst_path_startup_bytes']} B, tick {budget['stack_worst_path_tick_bytes']} B); flash {flash} B; RAM {ram} B -> {build / 'budget.json'}")
    for goal, met in budget["goals"].items():
        if not met:
            print(f"budget: goal missed: {goal}")
    flown = figures.get("state") == STATE_DONE and figures.get("overruns") == 0
    if rc != 0 or not flown or not tasks:
        print(f"budget: the run failed (exit {rc})", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
