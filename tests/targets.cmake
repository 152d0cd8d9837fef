# Run-time targets in the controller and the simulation, and the targets file's parser.
robotenis_add_test(test_target_sim SOURCES test_target_sim.cpp
  LIBS robotenis_simulation robotenis_config robotenis_warnings LABELS sim)
target_compile_definitions(test_target_sim PRIVATE ROBOTENIS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# The lock-free queue targets enter the core through: a producer thread against the consumer.
# Label tsan: also run under ThreadSanitizer by `make tsan`.
robotenis_add_test(test_spsc_queue SOURCES test_spsc_queue.cpp LIBS robotenis_firmware robotenis_warnings
  LABELS core tsan)
