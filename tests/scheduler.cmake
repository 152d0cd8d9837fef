# The allocation counter: replaces the global operator new / delete in the
# binaries that link it. An OBJECT library, so that its definitions are linked
# as objects ahead of libCppUTest, whose MemoryLeakWarningPlugin defines the
# same operators; --allow-multiple-definition lets the first (ours) win.
# Any suite can link it: robotenis_add_test(... LIBS robotenis_alloc_counter).
if(NOT TARGET robotenis_alloc_counter)
  add_library(robotenis_alloc_counter OBJECT ${CMAKE_CURRENT_LIST_DIR}/support/alloc_counter.cpp)
  target_include_directories(robotenis_alloc_counter PUBLIC ${CMAKE_CURRENT_LIST_DIR})
  target_link_libraries(robotenis_alloc_counter PRIVATE robotenis_warnings)
  target_link_options(robotenis_alloc_counter INTERFACE LINKER:--allow-multiple-definition)
  # Leak detection is inert where the counter owns operator new; turning off
  # CppUTest's `new` macro also lets test files use placement and nothrow new.
  target_compile_definitions(robotenis_alloc_counter INTERFACE CPPUTEST_MEM_LEAK_DETECTION_DISABLED)
endif()

# Until firmware/CMakeLists.txt includes the scheduler's sources itself.
if(NOT ROBOTENIS_SCHEDULER_IN_FIRMWARE)
  include(${CMAKE_CURRENT_LIST_DIR}/../firmware/scheduler/sources.cmake)
endif()

robotenis_add_test(test_scheduler
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_scheduler.cpp
  LIBS robotenis_firmware robotenis_alloc_counter robotenis_warnings
  LABELS unit)
