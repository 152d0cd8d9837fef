#!/usr/bin/env bash
# The firmware rules: the code that runs on the board, in the simulation and
# one day on a microcontroller includes no OS or platform header, allocates
# nothing on the heap and throws nothing. They hold for firmware/ and for the
# drivers that belong to the firmware: the CANopen master (drivers/canopen/)
# and the OS-free CAN layer under it (frame, bus interface, wire format, ring
# buffer, in-memory bus). Only the SocketCAN backend touches the OS.
# This check fails the test suite on any line that breaks the rules (comments
# excepted) and names every file it checked.
set -u
root=${1:-$(cd "$(dirname "$0")/.." && pwd)}
pattern='#include *<(iostream|fstream|sstream|thread|mutex|chrono|linux/|sys/|unistd\.h|pthread\.h|time\.h|ctime|signal\.h|fcntl\.h|vector|string|map|memory|functional|exception|stdexcept)>|\bmalloc *\(|\bcalloc *\(|\bfree *\(|\bthrow\b|\btry *\{|\bcatch *\(|std::(vector|string|map|function|shared_ptr|unique_ptr|make_unique|make_shared|thread|cout|cerr)\b|\bnew +[A-Za-z_]|\bdelete +[A-Za-z_]'

# The files under the rules: all of firmware/ and drivers/canopen/, and the
# OS-free part of drivers/can/ (everything but the SocketCAN backend).
files=()
while IFS= read -r -d '' f; do files+=("$f"); done < <(
  { find "$root/firmware" "$root/drivers/canopen" \( -name '*.hpp' -o -name '*.cpp' -o -name '*.h' \) -print0
    find "$root/drivers/can" \( -name '*.hpp' -o -name '*.cpp' -o -name '*.h' \) ! -name 'socketcan_bus.*' -print0
  } | sort -z)
if [ "${#files[@]}" -eq 0 ]; then
  echo "no firmware files found under $root"
  echo "1 failed, 0 passed"
  exit 1
fi

# Strip // comments (and lines inside /* */ blocks that start with *), then match.
hits=$(awk '{ line = $0; sub(/\/\/.*/, "", line); if (line !~ /^[ \t]*\*/) print FILENAME ":" FNR ": " line }' "${files[@]}" |
  grep -E "$pattern")
if [ -n "$hits" ]; then
  echo "firmware/, drivers/canopen/ and the OS-free CAN layer must stay free of OS headers, heap and exceptions; offending lines:"
  echo "$hits"
  echo "1 failed, 0 passed"
  exit 1
fi
echo "firmware purity: ${#files[@]} files checked, none includes an OS header, allocates or throws:"
for f in "${files[@]}"; do echo "  ${f#"$root"/}"; done
