#!/bin/sh
# Inside the VM (make soak, tests/vm/soak.sh): robotenis-fw and robotenis-plant
# on vcan0 fly the short motion back to back for DURATION seconds, the plant
# injecting drive faults at random moments (seeded), this script the operator
# that resets every fault stop over UDP. At the end it checks and reports:
#   - no fault was missed: every drive fault the plant caused (injected, or its
#     SYNC watchdog) reached the firmware (its fault EMCYs received);
#   - every motion either completed or stopped for a reported reason;
#   - every accepted reset recovered;
#   - the firmware's RSS did not grow and no file descriptor leaked (both
#     sampled from /proc/PID every 5 s, from the first sample after 10 s on);
#   - the overrun and missed-cycle counts (reported, not bounded: the VM's CPU
#     is emulated and gives no real-time guarantee).
# Usage: soak_guest.sh DURATION SEED
set -u
DURATION=${1:-120}
SEED=${2:-1}
TAG=soak
. /work/operator.sh
robotenis-plant --can vcan0 --brakes --sync-timeout-ms 50 --fault-every 5,12 --fault-seed "$SEED" \
  --json /work/plant.json 2>/work/plant.log &
PLANT=$!
sleep 0.3
# The heartbeat timeout is 100 ms here, as in firmware_plant_vcan: at the default 30 ms the
# emulated CPU's stalls of the plant stopped 26 of 69 flights of an idle machine's soak.
robotenis-fw --can vcan0 --motion /work/motion-short.csv --vmax 2 --amax 39.24 --max-missed-tpdo 20 \
  --heartbeat-timeout-ms 100 --approach-speed 0.2 --udp-port "$PORT" --repeat-for "$DURATION" --json /work/fw.json 2>/work/fw.log &
FW=$!
# The operator starts once the firmware answers on its UDP port (its start-up can take seconds here).
i=0
while alive $FW && [ $i -lt 60 ] && ! robotenis-fwcmd --port "$PORT" STATUS >/dev/null 2>&1; do
  sleep 0.5; i=$((i + 1))
done
t0=$(date +%s)
next_sample=0
signals=0
: >/work/samples.txt
# The operator: SIGUSR1 (RESET) once a second, the shell's own kill (no process
# to start: the emulated CPU is the firmware's). A reset while the robot flies
# is refused and counted (resets_refused); at a stop it recovers the robot.
while alive $FW; do
  now=$(($(date +%s) - t0))
  if [ $now -ge $next_sample ]; then
    rss=$(awk '/^VmRSS:/ {print $2}' /proc/$FW/status)
    fds=$(ls /proc/$FW/fd | wc -l)
    [ -n "$rss" ] && echo "$now $rss $fds" >>/work/samples.txt
    next_sample=$((now + 5))
  fi
  if [ $now -gt $((DURATION + 150)) ]; then
    echo "soak: the firmware did not end 150 s after its repeat time: SIGTERM"
    kill -TERM $FW
    break
  fi
  kill -USR1 $FW 2>/dev/null && signals=$((signals + 1))
  sleep 1
done
wait $FW; fw_rc=$?
kill -TERM $PLANT; wait $PLANT; plant_rc=$?
wall=$(($(date +%s) - t0))
echo "soak: --- robotenis-fw's log"; cat /work/fw.log
echo "soak: --- robotenis-plant's log (last 20 lines)"; tail -n 20 /work/plant.log
echo "soak: --- fw.json"; cat /work/fw.json
echo "soak: --- RSS / fd samples (s, kB, fds)"; cat /work/samples.txt

started=$(jnum /work/fw.json motions_started)
completed=$(jnum /work/fw.json motions_completed)
stopped=$(jnum /work/fw.json motions_stopped)
inj=$(jnum /work/plant.json faults_injected)
wd=$(jnum /work/plant.json sync_timeouts)
seen=$(jnum /work/fw.json emcy_faults)
events=$(jnum /work/fw.json fault_events)
accepted=$(jnum /work/fw.json resets_accepted)
recovered=$(jnum /work/fw.json resets_recovered)
refused=$(jnum /work/fw.json resets_refused)
rfailed=$(jnum /work/fw.json resets_failed)
# The samples from 10 s on (the first flights and the first reset have allocated what they will).
awk '$1 >= 10' /work/samples.txt >/work/steady.txt
n_samples=$(wc -l </work/steady.txt)
rss0=$(head -n 1 /work/steady.txt | awk '{print $2}')
rss1=$(tail -n 1 /work/steady.txt | awk '{print $2}')
rss_max=$(awk 'BEGIN {m = 0} $2 > m {m = $2} END {print m}' /work/steady.txt)
fd0=$(head -n 1 /work/steady.txt | awk '{print $3}')
fd_other=$(awk -v f="$fd0" '$3 != f' /work/steady.txt | wc -l)
reasons=$(sed -n '/"stops": {/,/}/p' /work/fw.json | grep -c '": ')
echo "soak: === summary (seed $SEED, $DURATION s asked, $wall s of wall time)"
echo "soak: motions: $started started, $completed completed, $stopped stopped"
echo "soak: faults: $inj injected + $wd by the drives' SYNC watchdog; $seen fault EMCYs received by the firmware ($events fault events of any kind)"
echo "soak: resets: $signals SIGUSR1 sent by the operator, $accepted accepted, $recovered recovered, $refused refused, $rfailed failed"
echo "soak: RSS: $rss0 kB at 10 s, $rss1 kB at the end, max $rss_max kB ($n_samples samples); fds: $fd0, $fd_other samples differ"
echo "soak: timing: timer overruns $(jnum /work/fw.json timer_overruns), missed cycles $(jnum /work/fw.json missed_cycles), tick overruns $(jnum /work/fw.json overruns), missed TPDOs $(jnum /work/fw.json missed_tpdo)"
echo "soak: recovery: reset to ready max $(sed -n '/"reset_to_ready"/,/}/s/.*"max_ms": \([0-9.]*\).*/\1/p' /work/fw.json) ms, fault to stopped max $(sed -n '/"fault_to_stopped"/,/}/s/.*"max_ms": \([0-9.]*\).*/\1/p' /work/fw.json) ms"
check "robotenis-fw exit 0 (ended after a completed motion)" [ $fw_rc -eq 0 ]
check "robotenis-plant exit 0" [ $plant_rc -eq 0 ]
check "faults were injected" [ "$inj" -ge 1 ]
check "no fault missed: fault EMCYs received = injected + watchdog" [ "$seen" -eq $((inj + wd)) ]
check "every motion completed or stopped" [ "$started" -eq $((completed + stopped)) ]
check "every stop has a reason (none is 'none')" sh -c '! sed -n "/\"stops\": {/,/}/p" /work/fw.json | grep -q "\"none\""'
check "stops are reported by reason" [ "$reasons" -ge 1 ]
check "every accepted reset recovered" [ "$recovered" -eq "$accepted" ]
check "no reset failed" [ "$rfailed" -eq 0 ]
check "RSS sampled" [ "$n_samples" -ge 2 ]
check "RSS did not grow" [ "$rss_max" -le "$rss0" ]
check "no file descriptor leaked" [ "$fd_other" -eq 0 ]
echo "soak: $failed check(s) failed"
if [ $failed -gt 0 ]; then  # what ended the run, where a log's tail is all that is kept
  echo "soak: the last lines of robotenis-fw's log:"
  tail -n 4 /work/fw.log | cut -c1-220 | sed 's/^/soak:   /'
fi
[ $failed -eq 0 ]
