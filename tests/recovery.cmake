# Recovery after a fault stop without a restart: the drive stack in lock step
# (master, in-memory bus with its bus-off recovery time, simulated drives, plant).
robotenis_add_test(test_recovery SOURCES test_recovery.cpp
  LIBS robotenis_simulation robotenis_config robotenis_alloc_counter robotenis_warnings LABELS sim)

# robotenis-fw's operator link: the UDP protocol, the receiver thread and its
# mailbox (on the loopback interface), SIGUSR1. Label tsan: also run by `make tsan`.
if(TARGET robotenis_operator_link)
  robotenis_add_test(test_operator_link SOURCES test_operator_link.cpp LIBS robotenis_operator_link robotenis_platform robotenis_warnings
                     LABELS tsan)
endif()

# The SocketCAN backend's tests that need no CAN kernel (the interface checks of
# open()), on the host: run under ThreadSanitizer by `make tsan` (label tsan),
# the rest of test_socketcan runs in the VM (socketcan_vm).
if(TARGET test_socketcan AND ROBOTENIS_TSAN)
  add_test(NAME test_socketcan_host COMMAND test_socketcan -v -sg SocketCanOpen -sn MissingInterfaceIsUnavailableAndNamed)
  add_test(NAME test_socketcan_host_names COMMAND test_socketcan -v -sg SocketCanOpen -sn BadNamesAndFiltersAreInvalidArguments)
  set_tests_properties(test_socketcan_host test_socketcan_host_names PROPERTIES LABELS tsan TIMEOUT 60)
endif()
