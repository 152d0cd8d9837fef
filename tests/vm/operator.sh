# Sourced by the guest scripts of the VM tests: the operator of robotenis-fw,
# over UDP with robotenis-fwcmd, and small readers of the JSON reports.
PORT=${PORT:-7000}
failed=0
check() {  # check DESCRIPTION COMMAND...: prints ok / FAILED, counts the failures
  d=$1; shift
  if "$@"; then echo "$TAG: ok: $d"; else echo "$TAG: FAILED: $d"; failed=$((failed + 1)); fi
}
jnum() {  # jnum FILE KEY: the number of the first "KEY": N line (one key a line, as the reports write)
  sed -n "s/^ *\"$2\": \(-\{0,1\}[0-9.e+-]*\).*/\1/p" "$1" | head -n 1
}
alive() {  # alive PID: the process runs (not exited, not a zombie)
  [ -r "/proc/$1/status" ] && ! grep -q '^State:.*Z' "/proc/$1/status"
}
status() { robotenis-fwcmd --port "$PORT" --timeout-ms 1000 STATUS 2>/dev/null; }
resets_sent=0
other_stops=0
# operate: one look at the firmware; a stop it waits in (not after a completed
# motion, no reset running) gets a RESET. Prints the status line.
operate() {
  s=$(status)
  case "$s" in
    *"mode=stopped"*"reset=resetting"*) ;;
    *"mode=stopped stop_reason=finished"*) ;;
    *"mode=stopped"*)
      robotenis-fwcmd --port "$PORT" RESET >/dev/null 2>&1 && resets_sent=$((resets_sent + 1)) ;;
  esac
  echo "$s"
}
