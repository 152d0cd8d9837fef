# Recovery after a fault stop without a restart: the drive stack in lock step
# (master, in-memory bus with its bus-off recovery time, simulated drives, plant).
robotenis_add_test(test_recovery SOURCES test_recovery.cpp LIBS robotenis_simulation robotenis_config robotenis_warnings LABELS sim)
