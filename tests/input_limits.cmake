# The limits on what the programs read (config/, firmware/params/, motion
# validation): special files, sizes, counts, durations, periods, parameters
# the drive bus cannot represent, and the guard in front of toml++.
robotenis_add_test(test_input_limits SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_input_limits.cpp
  LIBS robotenis_config robotenis_canopen robotenis_warnings LABELS unit TIMEOUT 60)
target_compile_definitions(test_input_limits PRIVATE ROBOTENIS_DATA_DIR="${CMAKE_SOURCE_DIR}/tools/data")
