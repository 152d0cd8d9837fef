#!/usr/bin/env bash
# Installs the Debian 12 packages of the MCU build (make mcu, the CTest label
# `mcu`): the bare-metal Arm toolchain with newlib-nano and its libstdc++, and
# QEMU's Arm system emulator (mps2-an500). Safe to run again.
#   tools/mcu/install-deps.sh          install what is missing
#   tools/mcu/install-deps.sh --check  only report what is missing (exit 1 if anything is)
set -euo pipefail

PACKAGES=(
  gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib  # Cortex-M7 cross build
  qemu-system-arm                                                           # the mps2-an500 machine
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
if [ "${1:-}" = "--check" ]; then
  echo "missing Debian packages for the MCU build: ${missing[*]} (run tools/mcu/install-deps.sh, or: apt-get install ${missing[*]})" >&2
  exit 1
fi

echo "mcu install-deps: installing ${missing[*]}" >&2
SUDO=
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then
    SUDO=sudo
  else
    echo "mcu install-deps: not root and no sudo. As root, run:" >&2
    echo "  apt-get update && apt-get install -y ${missing[*]}" >&2
    exit 1
  fi
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "mcu install-deps: done" >&2
