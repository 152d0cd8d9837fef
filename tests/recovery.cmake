# Recovery after a fault stop without a restart: the drive stack in lock step
# (master, in-memory bus with its bus-off recovery time, simulated drives, plant).
robotenis_add_test(test_recovery SOURCES test_recovery.cpp LIBS robotenis_simulation robotenis_config robotenis_warnings LABELS sim)

# robotenis-fw's operator link: the UDP protocol, the receiver thread and its
# mailbox (on the loopback interface), SIGUSR1. Label tsan: also run by `make tsan`.
if(TARGET robotenis_operator_link)
  robotenis_add_test(test_operator_link SOURCES test_operator_link.cpp LIBS robotenis_operator_link robotenis_warnings
                     LABELS tsan)
endif()
