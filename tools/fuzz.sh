#!/usr/bin/env bash
# make fuzz: runs every libFuzzer harness of tests/fuzz/ for FUZZ_SECONDS
# (default 60) under AddressSanitizer + UBSan, from its committed seed corpus.
#   tools/fuzz.sh BUILD_DIR [HARNESS...]
# New inputs go to BUILD_DIR/corpus/<harness>/ (the committed seeds are read,
# never written); a crash or a violated property leaves its input in
# BUILD_DIR/crashes/ and fails the run. Prints, per harness, the runs, the
# executions per second and the coverage (libFuzzer's edge count "cov" and
# feature count "ft"), and writes them to BUILD_DIR/fuzz.json.
set -uo pipefail
cd "$(dirname "$0")/.." || exit 1
build=${1:-build/fuzz}
shift || true
seconds=${FUZZ_SECONDS:-60}
harnesses=("$@")
if [ ${#harnesses[@]} -eq 0 ]; then
  harnesses=(motion_file robot_toml can_frame cia402_master sdo_client simulated_drive target_protocol)
fi
mkdir -p "$build/crashes" "$build/logs"
failed=()
json="["
sep=""
for h in "${harnesses[@]}"; do
  bin="$build/fuzz/fuzz_$h"
  if [ ! -x "$bin" ]; then
    echo "fuzz: $bin is missing (build the fuzz_harnesses target)" >&2
    failed+=("$h")
    continue
  fi
  mkdir -p "$build/corpus/$h"
  log="$build/logs/$h.log"
  # -rss_limit_mb and -timeout turn memory exhaustion and hangs into findings too.
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
    "$bin" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=4096 -print_final_stats=1 \
    -artifact_prefix="$build/crashes/$h-" "$build/corpus/$h" "tests/fuzz/$h" >"$log" 2>&1
  rc=$?
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  eps=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*')
  ft=$(grep -o 'ft: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*')
  corpus=$(find "$build/corpus/$h" -type f | wc -l)
  status=ok
  if [ $rc -ne 0 ]; then
    status=FAILED
    failed+=("$h")
    grep -m3 -E 'fuzz property violated|ERROR: AddressSanitizer|runtime error|ERROR: libFuzzer|Assertion' "$log" >&2
  fi
  printf 'fuzz %-16s %s: %s runs in %s s, %s exec/s, cov %s, ft %s, corpus %s (log %s)\n' "$h" "$status" \
    "${runs:-?}" "$seconds" "${eps:-?}" "${cov:-?}" "${ft:-?}" "$corpus" "$log"
  json+="$sep{\"harness\":\"$h\",\"ok\":$([ $status = ok ] && echo true || echo false),\"seconds\":$seconds,"
  json+="\"runs\":${runs:-0},\"exec_per_s\":${eps:-0},\"cov\":${cov:-0},\"ft\":${ft:-0},\"corpus\":$corpus}"
  sep=","
done
echo "$json]" >"$build/fuzz.json"
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: FAILED: ${failed[*]} (inputs in $build/crashes/; copy each into tests/fuzz/<harness>/ as a regression test)" >&2
  exit 1
fi
echo "fuzz: every harness ran ${seconds} s without a violated property (figures in $build/fuzz.json)"
