#!/usr/bin/env bash
# The static analysis behind `make lint`. Three passes; every finding is an error:
#   1. cppcheck over firmware/, drivers/, host_sim/, platform/, tools/ (and config/, system/);
#   2. tools/format.sh --check: every C++ file is laid out as .clang-format says;
#   3. clang-tidy over every .cpp of the host build (build/host/compile_commands.json) but
#      tests/ (LINT_TESTS=1 adds them: 63 files, ~2 minutes on 2 cores; the tests are built
#      with the same warnings as errors), with .clang-tidy (bugprone-*, cert-err33-c, function size) and, in firmware/ and
#      drivers/, their own .clang-tidy (60-line functions, no magic numbers).
# All three run even when one fails; the summary at the end counts the findings per
# folder and per check. Installs clang-tidy, clang-format and cppcheck if missing.
#
#   tools/lint.sh                 all three passes
#   tools/lint.sh --tidy [FILE..] clang-tidy only (on these .cpp files, or all)
# BUILD_DIR (default build/host), JOBS (default 2) and CMAKE_FLAGS as in the Makefile.
set -uo pipefail
cd "$(dirname "$0")/.." || exit 1
ROOT=$(pwd)
BUILD_DIR=${BUILD_DIR:-build/host}
JOBS=${JOBS:-2}
DIRS=(firmware drivers host_sim platform tools tests config system)
LINT_TESTS=${LINT_TESTS:-0}

# --- the tools ---------------------------------------------------------------
PACKAGES=(clang-tidy clang-format cppcheck)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "lint: installing ${missing[*]}" >&2
  SUDO=
  if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1; then
      SUDO=sudo
    else
      echo "lint: not root and no sudo. As root, run:" >&2
      echo "  apt-get update && apt-get install -y ${missing[*]}" >&2
      exit 1
    fi
  fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq && $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null || exit 1
fi
pick() { for b in "$@"; do command -v "$b" >/dev/null 2>&1 && { echo "$b"; return; }; done; }
CLANG_TIDY=${CLANG_TIDY:-$(pick clang-tidy-14 clang-tidy)}
export CLANG_FORMAT=${CLANG_FORMAT:-$(pick clang-format-14 clang-format)}

only_tidy=0
if [ "${1:-}" = "--tidy" ]; then
  only_tidy=1
  shift
fi

existing=()
for d in "${DIRS[@]}"; do [ -d "$d" ] && existing+=("$d"); done
failed=()
start=$(date +%s)

# --- 1. cppcheck --------------------------------------------------------------
if [ $only_tidy -eq 0 ]; then
  cpp_dirs=()
  for d in "${existing[@]}"; do [ "$d" != tests ] && cpp_dirs+=("$d"); done
  echo "lint: cppcheck over ${cpp_dirs[*]}"
  if ! cppcheck --quiet --error-exitcode=1 --std=c++17 --enable=warning,performance,portability \
    --inline-suppr --suppress=missingIncludeSystem -I firmware -I . "${cpp_dirs[@]}"; then
    failed+=("cppcheck")
  fi

# --- 2. clang-format ------------------------------------------------------------
  echo "lint: clang-format --check"
  tools/format.sh --check || failed+=("format")
fi

# --- 3. clang-tidy --------------------------------------------------------------
db="$BUILD_DIR/compile_commands.json"
# Configure (not build) the host tree, so that the database lists every source.
# shellcheck disable=SC2086  # CMAKE_FLAGS is a list of words
if ! cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release ${CMAKE_FLAGS:-} >/dev/null; then
  echo "lint: cmake could not configure $BUILD_DIR" >&2
  exit 1
fi
if [ $# -gt 0 ]; then
  sources=("$@")
else
  tidy_dirs=()
  for d in "${existing[@]}"; do [ "$d" != tests ] || [ "$LINT_TESTS" = 1 ] && tidy_dirs+=("$d"); done
  mapfile -t sources < <(python3 - "$db" "$ROOT" "${tidy_dirs[@]}" <<'EOF'
import json, os, sys
db, root, dirs = sys.argv[1], sys.argv[2], sys.argv[3:]
seen = set()
for entry in json.load(open(db)):
    path = os.path.relpath(os.path.join(entry["directory"], entry["file"]), root)
    if path.split(os.sep)[0] in dirs and path.endswith(".cpp") and path not in seen:
        seen.add(path)
        print(path)
EOF
  )
fi
logs=$(mktemp -d)
trap 'rm -rf "$logs"' EXIT
echo "lint: clang-tidy over ${#sources[@]} files (-j$JOBS)"
# clang-diagnostic-*: clang's view of the project's warning flags, errors whether or
# not the build was configured with ROBOTENIS_WERROR.
export CLANG_TIDY BUILD_DIR logs
# shellcheck disable=SC2016  # expanded by the inner shell
printf '%s\0' "${sources[@]}" | xargs -0 -P "$JOBS" -I{} sh -c \
  '"$CLANG_TIDY" -p "$BUILD_DIR" --quiet --extra-arg=-Wno-unknown-warning-option "$1" \
     >"$logs/$(echo "$1" | tr / _).log" 2>&1 || echo "$1" >>"$logs/failed"' sh {}
tidy_files_failed=0
[ -f "$logs/failed" ] && tidy_files_failed=$(wc -l <"$logs/failed")
# A header's finding comes once per file that includes it: keep each once.
findings="$logs/findings"
# A function-size finding takes its line count from the note that follows it.
cat "$logs"/*.log 2>/dev/null | sed "s|^$ROOT/||" | awk '
  /^[^ ]*:[0-9]+:[0-9]+: (warning|error): / { if (f != "") print f; f = $0; next }
  f != "" && / note: [0-9]+ lines including whitespace and comments/ {
    match($0, /[0-9]+ lines including.*/); f = f "  (" substr($0, RSTART, RLENGTH) ")"; print f; f = ""; next }
  END { if (f != "") print f }' | sort -u | sort -t: -k1,1 -k2,2n -k3,3n >"$findings"
compile_errors=$(cat "$logs"/*.log 2>/dev/null | grep -c '^Error while processing' || true)
count=$(wc -l <"$findings")
if [ "$count" -gt 0 ]; then
  echo "lint: clang-tidy findings:"
  sed 's/^/  /' "$findings"
fi
if [ "$count" -gt 0 ] || [ "$tidy_files_failed" -gt 0 ]; then
  failed+=("clang-tidy")
fi

# --- summary ------------------------------------------------------------------
echo
echo "lint: clang-tidy: $count findings in ${#sources[@]} files ($tidy_files_failed files failed, $compile_errors with compile errors)"
if [ "$count" -gt 0 ]; then
  echo "  per folder:"
  sed -E 's#^(firmware/[^/:]*|drivers/[^/:]*|host_sim/canopen|tests/support|[^/:]*)/.*#\1#' "$findings" | sort | uniq -c | sort -rn |
    sed 's/^/    /'
  echo "  per check:"
  sed -E 's/.*\[([a-z][a-z0-9.-]*)(,[^]]*)?\].*/\1/' "$findings" | sort | uniq -c | sort -rn | sed 's/^/    /'
fi
echo "lint: $(($(date +%s) - start)) s"
if [ ${#failed[@]} -gt 0 ]; then
  echo "lint: FAILED: ${failed[*]}" >&2
  exit 1
fi
echo "lint: all clean"
