# The CANopen layer of the drive bus: the codec, units and SDO client
# (test_canopen_codec), the CiA 402 master against three simulated drives on
# the in-memory bus (test_canopen_master), and no allocation on the cyclic
# path (test_canopen_alloc, with the allocation counter).
robotenis_add_test(test_canopen_codec
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_canopen_codec.cpp
  LIBS robotenis_canopen robotenis_warnings
  LABELS unit)

robotenis_add_test(test_canopen_master
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_canopen_master.cpp
  LIBS robotenis_canopen robotenis_sim_canopen robotenis_warnings
  LABELS unit)

# The allocation counter, defined as tests/scheduler.cmake does (whichever
# fragment comes first defines it; to be defined once, in tests/, at the merge).
if(NOT TARGET robotenis_alloc_counter)
  add_library(robotenis_alloc_counter OBJECT ${CMAKE_CURRENT_LIST_DIR}/support/alloc_counter.cpp)
  target_include_directories(robotenis_alloc_counter PUBLIC ${CMAKE_CURRENT_LIST_DIR})
  target_link_libraries(robotenis_alloc_counter PRIVATE robotenis_warnings)
  target_link_options(robotenis_alloc_counter INTERFACE LINKER:--allow-multiple-definition)
  target_compile_definitions(robotenis_alloc_counter INTERFACE CPPUTEST_MEM_LEAK_DETECTION_DISABLED)
endif()
robotenis_add_test(test_canopen_alloc
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_canopen_alloc.cpp
  LIBS robotenis_canopen robotenis_sim_canopen robotenis_alloc_counter robotenis_warnings
  LABELS unit)
