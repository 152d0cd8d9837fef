#!/usr/bin/env bash
# Smoke test of the cross-built board binaries (make target): they are 64-bit
# Arm executables, they run (under qemu-aarch64), and they compute what the
# host build computes.
#   tools/check_target.sh TARGET_BUILD_DIR [HOST_BUILD_DIR]
set -uo pipefail
tdir=${1:?usage: check_target.sh TARGET_BUILD_DIR [HOST_BUILD_DIR]}
hdir=${2:-}
qemu=$(command -v qemu-aarch64-static || command -v qemu-aarch64 || true)
passed=0
failed=0
check() {  # check NAME COMMAND...: passes when the command exits 0
  local name=$1
  shift
  if "$@" >/tmp/robotenis-target-check.$$ 2>&1; then
    passed=$((passed + 1))
    echo "  ok   $name"
  else
    failed=$((failed + 1))
    echo "  FAIL $name"
    sed 's/^/       /' /tmp/robotenis-target-check.$$
  fi
}
if [ -z "$qemu" ]; then
  echo "check_target: error: qemu-aarch64 not found (apt-get install qemu-user-static)" >&2
  echo "0 passed, 1 failed"
  exit 1
fi
echo "check_target: $tdir/bin under $qemu"
for b in robotenis-fw robotenis-plant robotenis; do
  check "$b is a static aarch64 executable" sh -c "aarch64-linux-gnu-readelf -h '$tdir/bin/$b' | grep -q 'AArch64' && ! aarch64-linux-gnu-readelf -d '$tdir/bin/$b' 2>/dev/null | grep -q NEEDED"
done
check "robotenis-fw --help" "$qemu" "$tdir/bin/robotenis-fw" --help
check "robotenis-fw names a missing CAN interface" sh -c "'$qemu' '$tdir/bin/robotenis-fw' --can nosuch0 2>&1 >/dev/null | grep -q \"CAN interface 'nosuch0'\"; test \$? -eq 0"
check "robotenis-fw rejects a bad number" sh -c "! '$qemu' '$tdir/bin/robotenis-fw' --can x --vmax fast 2>/dev/null"
if [ -n "$hdir" ] && [ -x "$hdir/bin/robotenis" ]; then
  check "ik on the board equals ik on the host" sh -c "test \"\$('$qemu' '$tdir/bin/robotenis' ik 0.1 -0.05 0.8)\" = \"\$('$hdir/bin/robotenis' ik 0.1 -0.05 0.8)\""
  check "the simulation on the board flies the motion" sh -c "'$qemu' '$tdir/bin/robotenis' sim | grep -q 'motion completed'"
fi
rm -f /tmp/robotenis-target-check.$$
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
