#!/usr/bin/env bash
# Formats the C++ sources of the project with the top-level .clang-format.
#   tools/format.sh           rewrite every C++ file in place
#   tools/format.sh --check   change nothing; list the files that are not formatted
#                             and exit 1 if there is any (make lint runs this)
#   tools/format.sh FILE...   format only these files
# CLANG_FORMAT picks the binary (default: clang-format-14, else clang-format).
set -euo pipefail
cd "$(dirname "$0")/.."

DIRS=(firmware drivers host_sim platform tools tests config system)

check=0
if [ "${1:-}" = "--check" ]; then
  check=1
  shift
fi

if [ -z "${CLANG_FORMAT:-}" ]; then
  if command -v clang-format-14 >/dev/null 2>&1; then
    CLANG_FORMAT=clang-format-14
  elif command -v clang-format >/dev/null 2>&1; then
    CLANG_FORMAT=clang-format
  else
    echo "format: clang-format not found (Debian package clang-format; tools/lint.sh installs it)" >&2
    exit 2
  fi
fi

files=()
if [ $# -gt 0 ]; then
  files=("$@")
else
  existing=()
  for d in "${DIRS[@]}"; do [ -d "$d" ] && existing+=("$d"); done
  while IFS= read -r -d '' f; do files+=("$f"); done < <(
    find "${existing[@]}" -type f \( -name '*.cpp' -o -name '*.hpp' -o -name '*.h' -o -name '*.cc' -o -name '*.hh' \) \
      -print0 | sort -z)
fi
[ ${#files[@]} -eq 0 ] && exit 0

if [ $check -eq 0 ]; then
  printf '%s\0' "${files[@]}" | xargs -0 -n 16 -P 2 "$CLANG_FORMAT" -i --style=file
  echo "format: ${#files[@]} files formatted with $("$CLANG_FORMAT" --version | sed 's/.*version \([0-9.]*\).*/\1/')"
  exit 0
fi

# One clang-format run over every file: it reports each unformatted place as
# "file:line:col: warning: ..."; keep the file names.
if ! report=$("$CLANG_FORMAT" --style=file --dry-run "${files[@]}" 2>&1); then
  echo "$report" >&2
  echo "format: $CLANG_FORMAT failed" >&2
  exit 2
fi
mapfile -t bad < <(sed -n 's/^\(.*\):[0-9]*:[0-9]*: warning: .*clang-format-violations.*/\1/p' <<<"$report" | sort -u)
if [ ${#bad[@]} -gt 0 ]; then
  echo "format: ${#bad[@]} of ${#files[@]} files are not formatted (run tools/format.sh):" >&2
  printf '  %s\n' "${bad[@]}" >&2
  exit 1
fi
echo "format: ${#files[@]} files formatted"
