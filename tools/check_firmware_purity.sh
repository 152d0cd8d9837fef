#!/usr/bin/env bash
# firmware/ is the same code on the board and in the simulation: no OS or
# platform header, no heap, no exceptions. This check fails the test suite on
# any line that breaks that (comments excepted).
set -u
root=${1:-$(cd "$(dirname "$0")/.." && pwd)}
pattern='#include *<(iostream|fstream|sstream|thread|mutex|chrono|linux/|sys/|unistd\.h|pthread\.h|time\.h|ctime|signal\.h|fcntl\.h|vector|string|map|memory|functional|exception|stdexcept)>|\bmalloc *\(|\bcalloc *\(|\bfree *\(|\bthrow\b|\btry *\{|\bcatch *\(|std::(vector|string|map|function|shared_ptr|unique_ptr|thread|cout|cerr)\b|\bnew +[A-Za-z_]|\bdelete +[A-Za-z_]'
# Strip // comments (and lines inside /* */ blocks that start with *), then match.
hits=$(find "$root/firmware" \( -name '*.hpp' -o -name '*.cpp' -o -name '*.h' \) -print0 |
  xargs -0 awk '{ line = $0; sub(/\/\/.*/, "", line); if (line !~ /^[ \t]*\*/) print FILENAME ":" FNR ": " line }' |
  grep -E "$pattern")
if [ -n "$hits" ]; then
  echo "firmware/ must stay free of OS headers, heap and exceptions; offending lines:"
  echo "$hits"
  echo "1 failed, 0 passed"
  exit 1
fi
echo "firmware purity: $(find "$root/firmware" -name '*.[ch]pp' | wc -l) files checked, none includes an OS header, allocates or throws"
