# robotenis_add_vm_test(): a CTest test (label vm) that runs programs inside the
# QEMU VM of run_vm.sh, with a CAN-enabled kernel and vcan0 up.
#
#   include(${CMAKE_SOURCE_DIR}/tests/vm/vm_test.cmake)
#   robotenis_add_vm_test(sil_vcan
#     TIMEOUT 300                                # CTest timeout (default 600)
#     VM_TIMEOUT 240                             # run_vm.sh --timeout (default 180)
#     SMP 2                                      # run_vm.sh --smp (default 1)
#     PROGS /usr/bin/candump                     # extra programs for /bin
#     FILES ${CMAKE_SOURCE_DIR}/tools/data/motion-tabletennis.csv   # into /work
#     COMMANDS $<TARGET_FILE:robotenis-plant> --iface vcan0 &
#              --next $<TARGET_FILE:robotenis-fw> --iface vcan0 --motion /work/motion-tabletennis.csv)
#
# COMMANDS are run_vm.sh's commands after `--`: separate them with --next; a
# command ending in & runs in the background (see the top of run_vm.sh).
include_guard(GLOBAL)

set(ROBOTENIS_VM_CACHE ${CMAKE_BINARY_DIR}/vm-cache CACHE PATH
    "Where run_vm.sh keeps the downloaded Debian kernel for the VM tests")
set(ROBOTENIS_RUN_VM ${CMAKE_CURRENT_LIST_DIR}/run_vm.sh CACHE INTERNAL "")

function(robotenis_add_vm_test name)
  cmake_parse_arguments(V "" "TIMEOUT;VM_TIMEOUT;SMP" "PROGS;FILES;COMMANDS" ${ARGN})
  if(NOT V_COMMANDS)
    message(FATAL_ERROR "robotenis_add_vm_test(${name}): no COMMANDS")
  endif()
  if(NOT V_TIMEOUT)
    set(V_TIMEOUT 600)
  endif()
  set(opts --cache ${ROBOTENIS_VM_CACHE})
  if(V_VM_TIMEOUT)
    list(APPEND opts --timeout ${V_VM_TIMEOUT})
  endif()
  if(V_SMP)
    list(APPEND opts --smp ${V_SMP})
  endif()
  foreach(p ${V_PROGS})
    list(APPEND opts --prog ${p})
  endforeach()
  foreach(f ${V_FILES})
    list(APPEND opts --file ${f})
  endforeach()
  add_test(NAME ${name} COMMAND ${ROBOTENIS_RUN_VM} ${opts} -- ${V_COMMANDS})
  # Alone: the VM's CPU is emulated, and a suite beside it (mcu_pil's QEMU) starves the two
  # processes in it until a drive's heartbeat comes late (seen on CI: heartbeat lost at bring-up).
  set_tests_properties(${name} PROPERTIES LABELS vm TIMEOUT ${V_TIMEOUT} RUN_SERIAL TRUE)
endfunction()
