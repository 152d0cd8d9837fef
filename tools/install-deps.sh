#!/usr/bin/env bash
# Installs the Debian 12 packages the RoboTenis controller needs to build, test,
# benchmark and plot. Safe to run again: it installs only what is missing.
#   tools/install-deps.sh           install what is missing
#   tools/install-deps.sh --check   only report what is missing (exit 1 if anything is)
#   tools/install-deps.sh --target  also the cross toolchain for the Arm board (make target)
#   tools/install-deps.sh --package also what the Debian packages need (make package)
#   tools/install-deps.sh --flash   also openocd, which programs the NUCLEO-H743ZI (make flash)
#   tools/install-deps.sh --ci      also ccache, the compiler cache of a CI run (.ci/run)
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config        # the build
  libeigen3-dev                           # fixed-size linear algebra (firmware/)
  cpputest                                # unit tests, run under CTest
  libtomlplusplus-dev                     # robot files (reference-robot.toml format)
  libcli11-dev                            # the robotenis command line
  nlohmann-json3-dev                      # the programs' JSON output
  python3-matplotlib python3-numpy        # plots (tools/plot_run.py)
  python3-pil                             # the animation of a game (tools/plot_play.py --animate)
  qemu-system-x86 busybox-static cpio     # the SocketCAN test in a small VM
  can-utils iproute2                      # candump/cansend, ip link for vcan
  gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib  # the Cortex-M7 image (make mcu)
  qemu-system-arm                         # runs it: golden vectors, budgets, processor in the loop
  cppcheck clang-tidy clang-format        # make lint
  libmujoco-dev libqhull-dev              # MuJoCo, the independent multibody reference (host_sim/mujoco); its CMake package needs qhull
  clang-14 libclang-rt-14-dev             # make fuzz: clang and its libFuzzer / sanitizer runtimes (libclang_rt.fuzzer)
)

check_only=false
for arg in "$@"; do
  case "$arg" in
    --target) PACKAGES+=(g++-aarch64-linux-gnu qemu-user-static) ;;  # cross compiler; qemu-aarch64 runs the smoke test
    --package) PACKAGES+=(g++-aarch64-linux-gnu binutils-aarch64-linux-gnu qemu-user-static lintian help2man systemd) ;;  # make package
    --flash) PACKAGES+=(openocd) ;;  # make flash: the board's ST-LINK
    --ci) PACKAGES+=(ccache) ;;  # .ci/run: one compile of what two builds share
    --check) check_only=true ;;
    *) echo "install-deps: unknown option '$arg' (--target, --package, --flash, --ci, --check)" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
if $check_only; then
  echo "missing Debian packages: ${missing[*]}" >&2
  exit 1
fi

echo "install-deps: installing ${missing[*]}" >&2
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then
    SUDO=sudo
  else
    echo "install-deps: not root and no sudo. As root, run:" >&2
    echo "  apt-get update && apt-get install -y ${missing[*]}" >&2
    exit 1
  fi
else
  SUDO=
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps: done" >&2
