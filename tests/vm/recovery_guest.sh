#!/bin/sh
# Inside the VM (tests/vm.cmake, firmware_recovery_vcan): fault, stop, recover,
# fly again, with robotenis-fw and robotenis-plant as two processes on vcan0.
#  1. the plant (with holding brakes, which hold the arms while the drives are
#     disabled) injects one drive fault (EMCY, Fault) 1.5 s after it started,
#     while the firmware flies the short motion back to back (--repeat-for);
#  2. the firmware stops in a controlled way and waits, drives disabled;
#     STATUS over UDP says so; bad datagrams are refused and move nothing;
#  3. RESET over UDP: the firmware resets the fault, enables the drives again
#     and flies again; it ends after its repeat time with a completed motion
#     (exit 0), having seen exactly the one fault the plant injected.
# Exit 0 when every check passed; each failed check is printed.
set -u
TAG=recovery
. /work/operator.sh
robotenis-plant --can vcan0 --brakes --sync-timeout-ms 50 --fault-every 1.5,1.5 --fault-count 1 --json /work/plant.json &
PLANT=$!
sleep 0.3
robotenis-fw --can vcan0 --motion /work/motion-short.csv --vmax 2 --amax 39.24 --max-missed-tpdo 20 \
  --heartbeat-timeout-ms 100 --approach-speed 0.2 --udp-port $PORT --repeat-for 10 --json /work/fw.json &
FW=$!
# Wait for the injected fault's stop (at most 120 s). The emulated VM gives no
# real-time guarantee: a stop for another reason (late feedback) is reset too.
i=0
while [ $i -lt 90 ]; do
  s=$(status)
  case "$s" in
    *"mode=stopped stop_reason=drive fault"*) break ;;
    *"mode=stopped"*"reset=resetting"*) ;;
    *"mode=stopped"*) echo "$s"; robotenis-fwcmd --port $PORT RESET; other_stops=$((other_stops + 1)) ;;
  esac
  sleep 1; i=$((i + 1))
done
echo "$s" | tee /work/status1.txt
echo "recovery: $other_stops stop(s) for other reasons, reset before the fault"
check "the fault stopped the robot; it waits" grep -q "mode=stopped stop_reason=drive fault" /work/status1.txt
robotenis-fwcmd --port $PORT --raw FLY >/work/bad1.txt; rc1=$?
robotenis-fwcmd --port $PORT --raw "reset" >/work/bad2.txt; rc2=$?
cat /work/bad1.txt /work/bad2.txt
check "bad datagrams are refused (ERR, exit 3)" [ $((rc1 * 10 + rc2)) -eq 33 ]
check "the reply names what was wrong" grep -q "bad command: 'FLY'" /work/bad1.txt
sleep 0.5
robotenis-fwcmd --port $PORT STATUS >/work/status2.txt
check "they changed nothing: still stopped" grep -q "mode=stopped stop_reason=drive fault" /work/status2.txt
robotenis-fwcmd --port $PORT RESET | tee /work/reset.txt
check "RESET accepted" grep -q "^OK reset" /work/reset.txt
sleep 2
status | tee /work/status3.txt
check "the reset was taken (STATUS counts it)" grep -q "resets=[1-9]" /work/status3.txt
# The firmware ends by itself after its repeat time with a completed motion;
# until then the operator resets any stop the VM's timing causes (a heartbeat or
# a feedback late by tens of ms: the emulated CPU gives no real-time guarantee).
i=0
while alive $FW && [ $i -lt 100 ]; do
  operate >/dev/null
  sleep 1; i=$((i + 1))
done
alive $FW && kill -TERM $FW
wait $FW; fw_rc=$?
echo "recovery: $resets_sent more reset(s) after stops the VM's timing caused"
kill -TERM $PLANT; wait $PLANT; plant_rc=$?
cat /work/fw.json /work/plant.json
check "robotenis-fw exit 0 (its last motion completed)" [ $fw_rc -eq 0 ]
check "robotenis-plant exit 0" [ $plant_rc -eq 0 ]
check "one fault injected" grep -q '"faults_injected": 1,' /work/plant.json
inj=$(jnum /work/plant.json faults_injected)
wd=$(jnum /work/plant.json sync_timeouts)
seen=$(jnum /work/fw.json emcy_faults)
echo "recovery: injected $inj, drive watchdog faults $wd, drive faults seen by the firmware $seen"
check "every drive fault seen (injected + watchdog)" [ "$seen" -eq $((inj + wd)) ]
check "resets recovered: all accepted" [ "$(jnum /work/fw.json resets_recovered)" -eq "$(jnum /work/fw.json resets_accepted)" ]
check "at least the one reset" [ "$(jnum /work/fw.json resets_recovered)" -ge 1 ]
check "the last motion completed" grep -q '"completed": true,' /work/fw.json
check "the drives end disabled, none faulted" grep -q '"drives_enabled": 0,' /work/plant.json
check "... none faulted" grep -q '"drives_faulted": 0,' /work/plant.json
echo "recovery: $failed check(s) failed"
[ $failed -eq 0 ]
