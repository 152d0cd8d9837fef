#!/usr/bin/env bash
# Runs an MCU image on QEMU's mps2-an500 (Cortex-M7), its console on stdout;
# the image's exit status (semihosting SYS_EXIT_EXTENDED) is this script's.
#   tools/mcu/run_qemu.sh [--icount] IMAGE.elf [TIMEOUT_S]
# --icount: virtual time counts instructions (1 instruction = 1 ns), deterministically.
set -euo pipefail
ICOUNT=()
if [ "${1:-}" = "--icount" ]; then
  ICOUNT=(-icount shift=0,align=off,sleep=off)
  shift
fi
IMAGE=${1:?usage: run_qemu.sh [--icount] IMAGE.elf [TIMEOUT_S]}
TIMEOUT=${2:-120}
command -v qemu-system-arm >/dev/null || {
  echo "run_qemu: qemu-system-arm not found: install qemu-system-arm (tools/install-deps.sh)" >&2; exit 1; }
[ -f "$IMAGE" ] || { echo "run_qemu: $IMAGE missing: run tools/mcu/build.sh" >&2; exit 1; }
set +e
timeout "$TIMEOUT" qemu-system-arm -M mps2-an500 -nographic -monitor none -serial stdio \
  -semihosting-config enable=on,target=native "${ICOUNT[@]}" -kernel "$IMAGE" </dev/null
rc=$?
set -e
[ $rc -eq 124 ] && echo "run_qemu: $IMAGE did not finish within ${TIMEOUT} s" >&2
exit $rc
