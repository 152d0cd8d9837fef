robotenis_add_test(test_scheduler
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_scheduler.cpp
  LIBS robotenis_firmware robotenis_alloc_counter robotenis_warnings
  LABELS unit)
