#!/usr/bin/env bash
# Checks the package's systemd units with systemd-analyze verify, as installed:
# the package is unpacked into a scratch root beside this machine's own units
# and the tools they call (ip, from iproute2, a dependency of the package).
# Any complaint fails, not only a non-zero status (systemd ignores a bad
# setting with a warning and exits 0).
#   tools/package/verify_units.sh PACKAGE.deb
set -uo pipefail
deb=${1:?usage: verify_units.sh PACKAGE.deb}
root=$(mktemp -d)
trap 'rm -rf "$root"' EXIT
dpkg-deb -x "$deb" "$root"
cp -an /lib/systemd/system/. "$root/lib/systemd/system/"
install -D -m 0755 "$(command -v ip)" "$root/usr/sbin/ip"
out=$(systemd-analyze verify --man=no --root="$root" robotenis-fw@can0.service robotenis-can@can0.service 2>&1)
rc=$?
if [ $rc -ne 0 ] || [ -n "$out" ]; then
  echo "verify_units: $deb: systemd-analyze verify failed (status $rc):" >&2
  echo "$out" >&2
  exit 1
fi
echo "verify_units: robotenis-fw@.service and robotenis-can@.service verify"
