# robotenis-fw and robotenis-plant as two processes on vcan0, inside the VM of
# tests/vm/run_vm.sh (a real Linux CAN stack; the build machine's kernel has none).
# Both firmware runs end at a fault stop (--exit-on-fault) instead of waiting for
# the operator's RESET (the recovery has its own test below).
#  1. the plant in the background; the firmware flies a short motion to completion
#     with a tracking error under 5 mm (measured by the firmware from the encoders),
#     then SIGTERM ends the plant (exit 0). The VM's CPU is emulated (TCG) and
#     gives no real-time guarantee: ticks run up to a few ms late and feedback
#     misses its cycle now and then (tens of times a run), so this test allows 20
#     consecutive missed cycles where the default, for a real bus, is 3, a
#     heartbeat 100 ms late instead of 30 (CI saw the plant's heartbeats stall
#     past 30 ms in four flights of six), and the drives' SYNC watchdog waits
#     50 ms instead of 10.
#     Its --log (every tick's telemetry as CSV) has the header identify reads and rows
#     of the motion's second half (motion_t 0.5-0.79 s) in the running state (2). Not
#     a fixed t: how long enabling takes depends on the emulated VM's speed.
#  2. the firmware on the short motion flown slowly (0.3 m/s, 5.1 s), stopped by
#     SIGTERM mid-motion: it must stop the robot in a controlled way and exit 0,
#     having flown part of the motion (its JSON report, one key a line, has a
#     motion_time_s above 0); the plant ends after 6 s with every drive disabled by
#     the firmware (none faulted, as its SYNC watchdog would leave them). It flew the
#     default 4 m/s motion until 3 of 4 of its runs failed in the emulated VM on stops
#     that had nothing to do with the SIGTERM (README, "The firmware on a real
#     (virtual) CAN bus").
if(TARGET robotenis-fw AND TARGET robotenis-plant)
  include(${CMAKE_CURRENT_SOURCE_DIR}/vm/vm_test.cmake)
  robotenis_add_vm_test(firmware_plant_vcan
    TIMEOUT 400 VM_TIMEOUT 240 SMP 2
    FILES ${CMAKE_CURRENT_SOURCE_DIR}/vm/motion-short.csv
    COMMANDS $<TARGET_FILE:robotenis-plant> --can vcan0 --brakes --sync-timeout-ms 50 &
             --next $<TARGET_FILE:robotenis-fw> --can vcan0 --motion /work/motion-short.csv --vmax 2 --amax 39.24
                    --fail-above-mm 5 --max-missed-tpdo 20 --heartbeat-timeout-ms 100 --exit-on-fault
                    --json /work/fw.json --log /work/fw.csv
             --next kill -TERM $BG1
             --next grep -q "^t,motion_t,state,segment,xd,yd,zd,x,y,z,alpha_d1" /work/fw.csv
             --next grep -qE "^[0-9.]+,0\\.[5-7][0-9]*,2," /work/fw.csv
             --next $<TARGET_FILE:robotenis-plant> --can vcan0 --brakes --sync-timeout-ms 50 --duration 6 --json /work/plant2.json &
             --next $<TARGET_FILE:robotenis-fw> --can vcan0 --motion /work/motion-short.csv --vmax 0.3 --amax 3
                    --max-missed-tpdo 20 --heartbeat-timeout-ms 100 --exit-on-fault --json /work/fw2.json &
             --next sleep 1.5
             --next kill -TERM $BG3
             --next sleep 5.5
             --next grep -q "\"stop_reason\": \"operator stop\"" /work/fw2.json
             --next grep -q "\"heartbeat_timeout_ms\": 100.0," /work/fw2.json
             --next grep -qE "\"motion_time_s\": ([1-9]|0\\.[0-9]*[1-9])" /work/fw2.json
             --next grep -q "\"drives_enabled\": 0," /work/plant2.json
             --next grep -q "\"drives_faulted\": 0," /work/plant2.json)
  # Alone on the machine: other tests' load makes the emulated VM's timing worse.
  set_tests_properties(firmware_plant_vcan PROPERTIES RUN_SERIAL TRUE)
endif()

# Recovery without a restart (tests/vm/recovery_guest.sh): a drive fault injected
# by the plant stops the robot; robotenis-fw waits; RESET over UDP (robotenis-fwcmd)
# resets the fault and the motion is flown again to its end.
if(TARGET robotenis-fw AND TARGET robotenis-plant AND TARGET robotenis-fwcmd)
  robotenis_add_vm_test(firmware_recovery_vcan
    TIMEOUT 400 VM_TIMEOUT 300 SMP 2
    PROGS $<TARGET_FILE:robotenis-plant> $<TARGET_FILE:robotenis-fw> $<TARGET_FILE:robotenis-fwcmd>
    FILES ${CMAKE_CURRENT_SOURCE_DIR}/vm/motion-short.csv ${CMAKE_CURRENT_SOURCE_DIR}/vm/recovery_guest.sh
          ${CMAKE_CURRENT_SOURCE_DIR}/vm/operator.sh
    COMMANDS sh /work/recovery_guest.sh)
  set_tests_properties(firmware_recovery_vcan PROPERTIES RUN_SERIAL TRUE)
endif()
