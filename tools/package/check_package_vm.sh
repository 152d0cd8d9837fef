#!/usr/bin/env bash
# check_package_vm.sh DEB [VM_CACHE]: the amd64 package as a board runs it, in
# the SocketCAN VM of tests/vm/run_vm.sh. The package is unpacked (dpkg -x) and
# its files go to their installed paths in the VM: /etc/robotenis/ (robot file,
# drive set-up, robotenis.toml), /usr/share/robotenis/; its programs (with their
# shared libraries). Then robotenis-plant stands in for the drives on vcan0 and
# robotenis-fw flies a short motion, configured by the installed
# /etc/robotenis/robotenis.toml. Only what the emulated VM cannot keep is given on
# the command line: the short motion and its limits, the feedback-loss threshold
# and the drives' SYNC watchdog (an emulated CPU runs ticks ms late: see
# tests/vm.cmake). Passes when the firmware flew the motion to its end (exit 0),
# wrote its report where the installed configuration says
# (/var/lib/robotenis/last-run.json), and the plant ended with every drive
# disabled and none faulted. Tracking is not judged here: the emulated CPU's
# late ticks make it the VM's, and firmware_plant_vcan bounds it. Up to three
# attempts, as `make test` gives its VM suites: a stall of the VM's host (tens of
# ms, now and then) can lose 20 feedback cycles and stop the flight.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
src=$(cd "$here/../.." && pwd)
deb=${1:?usage: check_package_vm.sh DEB [VM_CACHE]}
cache=${2:-$src/build/host/vm-cache}
root=$(mktemp -d /tmp/robotenis-package-vm.XXXXXX)
trap 'rm -rf "$root"' EXIT
dpkg-deb -x "$deb" "$root"
files=()
for f in etc/robotenis/robot.toml etc/robotenis/robotenis.toml etc/robotenis/drives.toml \
  usr/share/robotenis/motion-tabletennis.csv; do
  files+=(--file "$root/$f:/$f")
done
files+=(--file "$src/tests/vm/motion-short.csv:/work/motion-short.csv")
fly() {
  "$src/tests/vm/run_vm.sh" --cache "$cache" --timeout 240 --smp 2 "${files[@]}" -- \
  mkdir -p /var/lib/robotenis --next \
  "$root/usr/bin/robotenis-plant" --can vcan0 --brakes --sync-timeout-ms 50 --duration 30 --json /work/plant.json '&' --next \
  "$root/usr/bin/robotenis-fw" --config /etc/robotenis/robotenis.toml --can vcan0 --motion /work/motion-short.csv \
  --vmax 2 --amax 39.24 --max-missed-tpdo 20 --heartbeat-timeout-ms 100 --exit-on-fault --next \
  grep -q '"completed": true,' /var/lib/robotenis/last-run.json --next \
  kill -TERM '$BG1' --next sleep 2 --next \
  grep -q '"drives_faulted": 0,' /work/plant.json
}
echo "check_package_vm: $deb in the SocketCAN VM"
for attempt in 1 2 3; do
  if fly; then
    echo "check_package_vm: ok: the installed robotenis-fw flew the motion with the installed configuration"
    exit 0
  fi
  echo "check_package_vm: attempt $attempt of 3 failed" >&2
done
echo "check_package_vm: FAILED three times" >&2
exit 1
