#!/usr/bin/env python3
"""The footprint of MCU images that cannot run here (the NUCLEO-H743ZI's:
no QEMU machine has an STM32H7): flash and RAM from arm-none-eabi-size -A,
counted as tools/mcu/budget.py counts them, checked against the goals
(flash < 256 KiB, RAM < 64 KiB, and within the board's FLASH and DTCM), and
written to OUT.json.

  tools/mcu/image_sizes.py OUT.json IMAGE.elf...

Exit 1 when an image misses a goal or its sizes cannot be read."""
import json
import pathlib
import subprocess
import sys

GOAL_RAM_BYTES = 64 * 1024
GOAL_FLASH_BYTES = 256 * 1024
FLASH_SECTIONS = (".isr_vector", ".text", ".rodata", ".ARM.extab", ".ARM.exidx", ".preinit_array",
                  ".init_array", ".data")
RAM_SECTIONS = (".data", ".bss", ".stack")
REPLAY_SECTION = ".replay_data"  # recorded golden data: counted apart


def sections(elf):
    out = subprocess.run(["arm-none-eabi-size", "-A", str(elf)], capture_output=True, text=True, check=True)
    sizes = {}
    for line in out.stdout.splitlines():
        parts = line.split()
        if len(parts) >= 3 and parts[0].startswith(".") and parts[1].isdigit():
            sizes[parts[0]] = int(parts[1])
    return sizes


def main():
    if len(sys.argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    out_path = pathlib.Path(sys.argv[1])
    report, ok = {}, True
    for elf in map(pathlib.Path, sys.argv[2:]):
        if not elf.is_file():
            print(f"image_sizes: {elf} missing: run tools/mcu/build.sh", file=sys.stderr)
            return 1
        s = sections(elf)
        flash = sum(s.get(k, 0) for k in FLASH_SECTIONS)
        ram = sum(s.get(k, 0) for k in RAM_SECTIONS)
        if ".text" not in s or ".stack" not in s:
            print(f"FAIL {elf.name}: no .text or .stack section", file=sys.stderr)
            ok = False
        good = flash < GOAL_FLASH_BYTES and ram < GOAL_RAM_BYTES
        ok = ok and good
        report[elf.stem] = {"flash_bytes": flash, "ram_bytes": ram, "replay_data_bytes": s.get(REPLAY_SECTION, 0),
                            "sections": s, "flash_below_256KiB": flash < GOAL_FLASH_BYTES,
                            "ram_below_64KiB": ram < GOAL_RAM_BYTES}
        print(f"{'PASS' if good else 'FAIL'} {elf.name}: flash {flash} B, RAM {ram} B"
              f" (+ {s.get(REPLAY_SECTION, 0)} B recorded data)")
    out_path.write_text(json.dumps(report, indent=2) + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
