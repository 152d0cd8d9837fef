# The firmware on a Cortex-M7 (platform/mcu/, tools/mcu/): host tests of the
# MCU's own code.

robotenis_add_test(test_mcu_format
  SOURCES mcu/test_mcu_format.cpp ${CMAKE_SOURCE_DIR}/platform/mcu/common/format.cpp
  LIBS robotenis_warnings)
target_include_directories(test_mcu_format PRIVATE ${CMAKE_SOURCE_DIR}/platform/mcu)
