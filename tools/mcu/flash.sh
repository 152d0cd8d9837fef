#!/usr/bin/env bash
# Programs an MCU image into a board over its debug probe with openocd, then
# resets it to run. Only the NUCLEO-H743ZI has a flash to program (the QEMU
# board loads its ELF at every run: tools/mcu/run_qemu.sh).
#   tools/mcu/flash.sh [BOARD [IMAGE.elf]]
#     BOARD  nucleo-h743zi (default)
#     IMAGE  default build/mcu/BOARD/robotenis-can.elf (the controller and the
#            CiA 402 master on FDCAN1); robotenis-fw.elf is the budget run
#            against the in-image drives, robotenis-golden.elf the golden vectors.
# The ST-LINK on the board's USB connector (CN1); the console is its virtual
# COM port (/dev/ttyACM0, 115200 8N1). Exit 1 naming the package when openocd is missing.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BOARD=${1:-nucleo-h743zi}
case "$BOARD" in
  nucleo-h743zi) CFG=board/st_nucleo_h743zi.cfg ;;
  mps2-an500) echo "flash: mps2-an500 is QEMU's board: nothing to flash (tools/mcu/run_qemu.sh IMAGE.elf)" >&2; exit 2 ;;
  *) echo "flash: unknown board '$BOARD' (nucleo-h743zi)" >&2; exit 2 ;;
esac
IMAGE=${2:-$ROOT/build/mcu/$BOARD/robotenis-can.elf}
[ -f "$IMAGE" ] || { echo "flash: $IMAGE missing: build it first (make mcu, or tools/mcu/build.sh build/host build/mcu $BOARD)" >&2; exit 2; }
command -v openocd >/dev/null || { echo "flash: openocd not found (install the Debian package openocd)" >&2; exit 1; }
# program: erase the sectors the image covers, write, verify against the ELF, reset and run.
exec openocd -f "$CFG" -c "program $(realpath "$IMAGE") verify reset exit"
