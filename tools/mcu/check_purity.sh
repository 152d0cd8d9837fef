#!/usr/bin/env bash
# The firmware's purity rules (tools/check_firmware_purity.sh: no OS header,
# no heap, no exceptions) over the MCU's own code, everything under
# platform/mcu/ that is linked into the images besides firmware/ and
# drivers/ (which that script checks itself). The rules are that script's,
# applied to a copy of platform/mcu/ laid out where it looks.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/drivers/can" "$tmp/drivers/canopen"
cp -r "$ROOT/platform/mcu" "$tmp/firmware"
out=$("$ROOT/tools/check_firmware_purity.sh" "$tmp" 2>&1) && rc=0 || rc=$?
# Name the files where they are (the script names them under its root).
echo "$out" | sed -e "s#$tmp/firmware#platform/mcu#g" -e 's#^  firmware/#  platform/mcu/#'

exit $rc
