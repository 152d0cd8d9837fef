#!/usr/bin/env python3
"""The vector table of a NUCLEO-H743ZI image, as the core will read it at
reset from 0x08000000 (its raw .bin, what openocd writes): the initial stack
pointer is _stack_top, inside the DTCM; every handler is a Thumb address
(bit 0 set) inside the flash image; reset, the faults, PendSV and the
TIM6_DAC interrupt (IRQ 54, the tick) are the handlers of those names.

  tools/mcu/check_vectors.py IMAGE.elf...   (IMAGE.bin beside each)"""
import pathlib
import struct
import subprocess
import sys

FLASH = (0x08000000, 0x08000000 + 2 * 1024 * 1024)
DTCM = (0x20000000, 0x20000000 + 128 * 1024)
EXCEPTIONS = 16 + 150
EXPECTED = {1: "Reset_Handler", 2: "Fault_Handler", 3: "Fault_Handler", 4: "Fault_Handler", 5: "Fault_Handler",
            6: "Fault_Handler", 14: "PendSV_Handler", 16 + 54: "Tim6Dac_Handler"}


def check(elf):
    symbols = {}
    for line in subprocess.run(["arm-none-eabi-nm", str(elf)], capture_output=True, text=True,
                               check=True).stdout.splitlines():
        parts = line.split()
        if len(parts) == 3:
            symbols[parts[2]] = int(parts[0], 16)
    raw = elf.with_suffix(".bin").read_bytes()
    words = struct.unpack(f"<{EXCEPTIONS}I", raw[:4 * EXCEPTIONS])
    errors = []
    if words[0] != symbols.get("_stack_top") or not DTCM[0] < words[0] <= DTCM[1]:
        errors.append(f"initial SP {words[0]:#x} is not _stack_top in the DTCM")
    end = FLASH[0] + len(raw)
    for n, v in enumerate(words[1:], start=1):
        if v & 1 == 0 or not FLASH[0] <= v < end:
            errors.append(f"exception {n}: {v:#x} is not a Thumb address in the image")
    for n, name in EXPECTED.items():
        if words[n] != symbols.get(name, -2) | 1:
            errors.append(f"exception {n}: {words[n]:#x}, not {name}")
    return errors


def main():
    status = 0
    for elf in map(pathlib.Path, sys.argv[1:]):
        errors = check(elf)
        print(("FAIL " if errors else "PASS ") + f"{elf.name}: vector table"
              + ("".join("\n  " + e for e in errors) if errors else f" ({EXCEPTIONS} entries)"))
        status |= 1 if errors else 0
    return status if len(sys.argv) > 1 else 2


if __name__ == "__main__":
    sys.exit(main())
