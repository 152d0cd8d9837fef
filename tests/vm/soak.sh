#!/usr/bin/env bash
# soak.sh BUILD_DIR [DURATION [SEED]]: the soak of `make soak`. robotenis-fw and
# robotenis-plant from BUILD_DIR fly back to back on vcan0 in the QEMU VM of
# run_vm.sh for DURATION seconds (default 120) with drive faults injected at
# random moments (SEED, default 1) and reset over UDP; soak_guest.sh checks and
# reports (no fault missed, every motion completed or stopped for a reason, RSS
# and fds steady, overruns and missed cycles). Exit 0 when every check passed.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
build=${1:?usage: soak.sh BUILD_DIR [DURATION [SEED]]}
duration=${2:-120}
seed=${3:-1}
[[ "$duration" =~ ^[0-9]+$ ]] && [ "$duration" -ge 10 ] || { echo "soak: DURATION must be a whole number of seconds >= 10, got '$duration'" >&2; exit 2; }
[[ "$seed" =~ ^[0-9]+$ ]] || { echo "soak: SEED must be a whole number, got '$seed'" >&2; exit 2; }
bin=$build/bin
for p in robotenis-fw robotenis-plant robotenis-fwcmd; do
  [ -x "$bin/$p" ] || { echo "soak: $bin/$p not built" >&2; exit 2; }
done
# Boot, the firmware's wait for its last motion, the checks: the VM's own limit.
exec "$here/run_vm.sh" --cache "$build/vm-cache" --timeout $((duration + 420)) --smp 2 \
  --prog "$bin/robotenis-plant" --prog "$bin/robotenis-fw" --prog "$bin/robotenis-fwcmd" \
  --file "$here/motion-short.csv" --file "$here/operator.sh" --file "$here/soak_guest.sh" \
  -- sh /work/soak_guest.sh "$duration" "$seed"
