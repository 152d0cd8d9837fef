#!/usr/bin/env bash
# Cross-builds the MCU images: the golden vectors from the host build first
# (HOST_BUILD/bin/make_golden), then platform/mcu for the Cortex-M7 into
# MCU_BUILD/<board>/ (robotenis-fw.elf, robotenis-golden.elf, their maps and sizes)
# for each board: mps2-an500 (QEMU) in MCU_BUILD itself, nucleo-h743zi in
# MCU_BUILD/tree-nucleo-h743zi with its images in MCU_BUILD/nucleo-h743zi.
#   tools/mcu/build.sh [HOST_BUILD [MCU_BUILD [BOARD]]]   defaults: build/host build/mcu all
# BOARD: all, mps2-an500 or nucleo-h743zi.
# Exits 1, naming the packages to install, when the toolchain is missing.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
HOST_BUILD=$(realpath -m "${1:-$ROOT/build/host}")
MCU_BUILD=$(realpath -m "${2:-$ROOT/build/mcu}")
BOARD=${3:-all}
case "$BOARD" in
  all) BOARDS="mps2-an500 nucleo-h743zi" ;;
  mps2-an500 | nucleo-h743zi) BOARDS=$BOARD ;;
  *) echo "mcu build: unknown board '$BOARD' (all, mps2-an500, nucleo-h743zi)" >&2; exit 2 ;;
esac
JOBS=${JOBS:-2}

"$ROOT/tools/install-deps.sh" --check || exit 1
for tool in arm-none-eabi-g++ arm-none-eabi-size; do
  command -v "$tool" >/dev/null || { echo "mcu build: $tool not found (install gcc-arm-none-eabi)" >&2; exit 1; }
done
MAKE_GOLDEN="$HOST_BUILD/bin/make_golden"
[ -x "$MAKE_GOLDEN" ] || { echo "mcu build: $MAKE_GOLDEN missing: build the host first (make build)" >&2; exit 1; }

GEN="$MCU_BUILD/generated"
mkdir -p "$GEN"
# Written to temporary names and moved only when changed, so an unchanged
# host build does not rebuild the images.
"$MAKE_GOLDEN" "$ROOT/tools/data/motion-tabletennis.csv" "$GEN/golden_data.cpp.new" "$GEN/motion_data.cpp.new"
# The short motion of the VM test, at its 2 m/s and 4 g, for the second PIL run.
"$MAKE_GOLDEN" --motion "$ROOT/tests/vm/motion-short.csv" 2 39.24 "$GEN/motion_short.cpp.new"
for f in golden_data.cpp motion_data.cpp motion_short.cpp; do
  if cmp -s "$GEN/$f.new" "$GEN/$f"; then rm "$GEN/$f.new"; else mv "$GEN/$f.new" "$GEN/$f"; fi
done

for board in $BOARDS; do
  # The QEMU board keeps the tree it always had; the others have one each.
  if [ "$board" = mps2-an500 ]; then tree="$MCU_BUILD"; else tree="$MCU_BUILD/tree-$board"; fi
  cmake -S "$ROOT/platform/mcu" -B "$tree" \
    -DCMAKE_TOOLCHAIN_FILE="$ROOT/cmake/toolchain-arm-none-eabi.cmake" -DCMAKE_BUILD_TYPE=Release \
    -DROBOTENIS_BOARD="$board" -DROBOTENIS_IMAGE_DIR="$MCU_BUILD/$board" -DROBOTENIS_WERROR="${ROBOTENIS_WERROR:-ON}" \
    -DROBOTENIS_GOLDEN_SOURCE="$GEN/golden_data.cpp" -DROBOTENIS_MOTION_SOURCE="$GEN/motion_data.cpp" \
    -DROBOTENIS_SHORT_MOTION_SOURCE="$GEN/motion_short.cpp" >/dev/null
  cmake --build "$tree" -j"$JOBS"
done
