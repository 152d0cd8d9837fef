# The scheduler's sources in the firmware library. Included by
# firmware/CMakeLists.txt (which then sets ROBOTENIS_SCHEDULER_IN_FIRMWARE),
# or, until then, by tests/scheduler.cmake.
target_sources(robotenis_firmware PRIVATE ${CMAKE_CURRENT_LIST_DIR}/scheduler.cpp)
