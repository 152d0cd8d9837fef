#!/usr/bin/env bash
# Checks built packages as installed (make package): each is unpacked into a
# scratch root; its programs run from there (the arm64 ones under qemu-aarch64
# with the cross libraries as their root) and compute what the host build
# computes; the configuration and the units are where the README says.
#   tools/package/check_package.sh HOST_BIN_DIR PACKAGE.deb...
set -uo pipefail
host=${1:?usage: check_package.sh HOST_BIN_DIR PACKAGE.deb...}
shift
failed=0
check() {  # check NAME COMMAND...
  local name=$1
  shift
  if "$@" >/tmp/robotenis-package-check.$$ 2>&1; then
    echo "  ok   $name"
  else
    echo "  FAIL $name"
    sed 's/^/       /' /tmp/robotenis-package-check.$$
    failed=$((failed + 1))
  fi
}
want=$("$host/robotenis" ik 0.1 -0.05 0.8)
for deb in "$@"; do
  root=$(mktemp -d)
  dpkg-deb -x "$deb" "$root"
  arch=$(dpkg-deb -f "$deb" Architecture)
  run=()
  [ "$arch" = arm64 ] && run=(qemu-aarch64-static -L /usr/aarch64-linux-gnu)
  echo "check_package: $deb ($arch)"
  for f in etc/robotenis/robot.toml etc/robotenis/robotenis.toml etc/robotenis/drives.toml etc/default/robotenis-can \
    lib/systemd/system/robotenis-fw@.service lib/systemd/system/robotenis-can@.service \
    usr/share/robotenis/motion-tabletennis.csv usr/share/man/man1/robotenis-fw.1.gz; do
    check "installs /$f" test -s "$root/$f"
  done
  check "robotenis ik from the package equals the host build's" \
    sh -c "test \"\$(${run[*]:-} '$root/usr/bin/robotenis' ik 0.1 -0.05 0.8)\" = '$want'"
  check "robotenis-fw --help runs" "${run[@]}" "$root/usr/bin/robotenis-fw" --help
  check "robotenis-fw reads the installed robot file" \
    "${run[@]}" "$root/usr/bin/robotenis" ik --robot "$root/etc/robotenis/robot.toml" 0.1 -0.05 0.8
  rm -rf "$root"
done
rm -f /tmp/robotenis-package-check.$$
[ "$failed" -eq 0 ]
