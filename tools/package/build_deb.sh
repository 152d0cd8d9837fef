#!/usr/bin/env bash
# Builds the robotenis Debian package from a build's binaries (make package).
#   tools/package/build_deb.sh BIN_DIR ARCH OUT_DIR [HELP_BIN_DIR]
# BIN_DIR holds robotenis, robotenis-fw and robotenis-plant built for ARCH (amd64, arm64);
# HELP_BIN_DIR holds the same programs built for this machine, run for the man pages
# (their --help texts; default BIN_DIR). The package goes to OUT_DIR/robotenis_VERSION_ARCH.deb
# and is checked with lintian (any error fails the build).
set -euo pipefail
bin=${1:?usage: build_deb.sh BIN_DIR ARCH OUT_DIR [HELP_BIN_DIR]}
arch=${2:?arch}
out=${3:?out dir}
help_bin=${4:-$bin}
here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/../.." && pwd)
version=$(sed -n 's/^project(robotenis.*VERSION \([0-9.]*\)).*/\1/p' "$src/CMakeLists.txt")
maintainer=${ROBOTENIS_MAINTAINER:-"RoboTenis controller maintainers <maintainers@robotenis.org>"}
case "$arch" in
  amd64) strip=strip ;;
  arm64) strip=aarch64-linux-gnu-strip ;;
  *) echo "build_deb: error: unknown architecture '$arch' (amd64 or arm64)" >&2; exit 2 ;;
esac
for p in robotenis robotenis-fw robotenis-plant robotenis-fwcmd; do
  [ -x "$bin/$p" ] || { echo "build_deb: error: $bin/$p not found (build it first)" >&2; exit 2; }
  [ -x "$help_bin/$p" ] || { echo "build_deb: error: $help_bin/$p not found" >&2; exit 2; }
done

stage=$(mktemp -d)
trap 'rm -rf "$stage"' EXIT
root="$stage/robotenis_${version}_$arch"
doc="$root/usr/share/doc/robotenis"
install -d "$root/DEBIAN" "$root/usr/bin" "$root/usr/lib/robotenis" "$root/etc/robotenis" "$root/etc/default" \
  "$root/usr/share/robotenis" "$root/usr/share/man/man1" "$root/lib/systemd/system" "$doc/examples"

for p in robotenis robotenis-fw robotenis-plant robotenis-fwcmd; do
  install -m 0755 "$bin/$p" "$root/usr/bin/$p"
  "$strip" --strip-unneeded --remove-section=.comment --remove-section=.note "$root/usr/bin/$p"
done
install -m 0755 "$here/can-up" "$root/usr/lib/robotenis/can-up"
install -m 0644 "$src/tools/data/reference-robot.toml" "$root/etc/robotenis/robot.toml"
install -m 0644 "$here/robotenis.toml" "$root/etc/robotenis/robotenis.toml"
install -m 0644 "$here/drives.toml" "$root/etc/robotenis/drives.toml"
install -m 0644 "$here/robotenis-can.default" "$root/etc/default/robotenis-can"
for m in "$src"/tools/data/motion-*.csv; do install -m 0644 "$m" "$root/usr/share/robotenis/"; done
install -m 0644 "$src/tools/plot_run.py" "$root/usr/share/robotenis/plot_run.py"
install -m 0644 "$src/tools/plot_verify.py" "$root/usr/share/robotenis/plot_verify.py"
install -m 0644 "$src/tools/plot_play.py" "$root/usr/share/robotenis/plot_play.py"
install -m 0644 "$src/tools/data/scene.toml" "$root/usr/share/robotenis/scene.toml"
install -m 0644 "$here/robotenis-fw@.service" "$here/robotenis-can@.service" "$root/lib/systemd/system/"
install -m 0644 "$here/80-robotenis-can.network" "$doc/examples/"
install -m 0644 "$here/copyright" "$doc/copyright"
sed -e "s/@VERSION@/$version/" -e "s/@MAINTAINER@/$maintainer/" -e "s/@DATE@/$(date -R -u -d @"${SOURCE_DATE_EPOCH:-$(date +%s)}")/" \
  "$here/changelog.in" | gzip -9n >"$doc/changelog.gz"
chmod 0644 "$doc/changelog.gz"

# Man pages from the programs' own --help texts.
declare -A what=(
  [robotenis]="the RoboTenis controller's command line: kinematics, dynamics and the simulation"
  [robotenis-fw]="the RoboTenis controller as a real-time process on a SocketCAN bus"
  [robotenis-plant]="simulated CiA 402 drives and the robot on a SocketCAN bus"
  [robotenis-fwcmd]="send one operator command (RESET, STOP, STATUS) to robotenis-fw over UDP"
)
for p in robotenis robotenis-fw robotenis-plant robotenis-fwcmd; do
  help2man --no-info --no-discard-stderr --version-string="$version" --name="${what[$p]}" \
    --section=1 "$help_bin/$p" | gzip -9n >"$root/usr/share/man/man1/$p.1.gz"
  chmod 0644 "$root/usr/share/man/man1/$p.1.gz"
done

# Dependencies: the shared libraries the binaries need, at this Debian release's versions.
needed=$(for p in robotenis robotenis-fw robotenis-plant robotenis-fwcmd; do
  readelf -d "$root/usr/bin/$p" | sed -n 's/.*NEEDED.*\[\(.*\)\]/\1/p'; done | sort -u)
deps=("iproute2")
for lib in $needed; do
  case "$lib" in
    libc.so.6 | libm.so.6) deps+=("libc6 (>= 2.36)") ;;
    libstdc++.so.6) deps+=("libstdc++6 (>= 12)") ;;
    libgcc_s.so.1) deps+=("libgcc-s1 (>= 3.0)") ;;
    libmujoco.so.2.2.2) deps+=("libmujoco2.2.2") ;;  # robotenis verify --mujoco, when the build found MuJoCo
    *) echo "build_deb: error: no Debian package known for $lib" >&2; exit 1 ;;
  esac
done
depends=$(printf '%s\n' "${deps[@]}" | sort -u | paste -sd, | sed 's/,/, /g')
size=$(du -sk "$root" | cut -f1)
cat >"$root/DEBIAN/control" <<CONTROL
Package: robotenis
Version: $version
Architecture: $arch
Maintainer: $maintainer
Installed-Size: $size
Depends: $depends
Recommends: python3-matplotlib, can-utils
Section: science
Priority: optional
Homepage: https://robotenis.org/
Description: real-time controller of the RoboTenis parallel robot
 The RoboTenis controller computes the inverse dynamics of a DELTA-type
 parallel robot with three rotary arms and runs a feed-forward PD law at
 1 kHz, commanding CiA 402 velocity-servo drives over CANopen on a SocketCAN
 interface. The package holds the firmware as a real-time process
 (robotenis-fw, started on a CAN interface by robotenis-fw@.service), a
 simulated robot on a CAN bus (robotenis-plant) and the command line
 (robotenis) with the software plant, the kinematics and the dynamics.
CONTROL
printf '/etc/robotenis/robot.toml\n/etc/robotenis/robotenis.toml\n/etc/robotenis/drives.toml\n/etc/default/robotenis-can\n' >"$root/DEBIAN/conffiles"
(cd "$root" && find . -path ./DEBIAN -prune -o -type f -printf '%P\0' | sort -z | xargs -0 md5sum) >"$root/DEBIAN/md5sums"

mkdir -p "$out"
deb="$out/robotenis_${version}_$arch.deb"
dpkg-deb --root-owner-group -Zxz --build "$root" "$deb" >/dev/null
echo "build_deb: $deb"
if command -v lintian >/dev/null 2>&1; then
  lintian --fail-on error --info "$deb"
  echo "build_deb: lintian: no errors"
else
  echo "build_deb: error: lintian not found (tools/install-deps.sh --package)" >&2
  exit 1
fi
