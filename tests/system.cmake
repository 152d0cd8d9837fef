# The one assembly of the control core (firmware/system/) and the loaders of config/.
robotenis_add_test(test_system SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_system.cpp
  LIBS robotenis_system robotenis_config robotenis_host_sim robotenis_warnings LABELS unit)
target_compile_definitions(test_system PRIVATE ROBOTENIS_DATA_DIR="${CMAKE_SOURCE_DIR}/tools/data")
