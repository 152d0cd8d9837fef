# The CAN bus layer: frame arithmetic and the in-process bus on the host; the
# SocketCAN backend on a real vcan interface inside a small QEMU VM (label vm).
robotenis_add_test(test_can_frame
  SOURCES test_can_frame.cpp
  LIBS robotenis_can robotenis_warnings)

robotenis_add_test(test_memory_bus
  SOURCES test_memory_bus.cpp
  LIBS robotenis_can robotenis_warnings)

# The SocketCAN backend needs a kernel with CAN, which the dev and CI machines
# lack: test_socketcan runs inside a small QEMU VM (tests/vm/run_vm.sh) with
# Debian's stock kernel and vcan0. Statically linked, so the VM needs no
# libraries (a sanitizer build links dynamically; run_vm.sh copies the libraries).
if(TARGET robotenis_socketcan)
  # CppUTest's archive defines operator new/delete; linked statically it must
  # come before libstdc++, which the pkg-config link line puts first.
  find_library(ROBOTENIS_CPPUTEST_A NAMES libCppUTest.a HINTS ${CPPUTEST_LIBDIR} REQUIRED)
  add_executable(test_socketcan test_can_socketcan.cpp support/cpputest_main.cpp)
  target_include_directories(test_socketcan PRIVATE ${CPPUTEST_INCLUDE_DIRS})
  target_link_libraries(test_socketcan PRIVATE ${ROBOTENIS_CPPUTEST_A} robotenis_socketcan robotenis_warnings)
  if(NOT ROBOTENIS_SANITIZE AND NOT ROBOTENIS_TSAN)
    target_link_options(test_socketcan PRIVATE -static)
  endif()
  set_target_properties(test_socketcan PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)

  include(${CMAKE_CURRENT_SOURCE_DIR}/vm/vm_test.cmake)
  # can-utils' cansend is the independent second sender of error and CAN FD frames.
  find_program(ROBOTENIS_CANSEND cansend)
  if(NOT ROBOTENIS_CANSEND)
    message(WARNING "cansend (can-utils) not found: socketcan_vm will fail; install can-utils")
  endif()
  robotenis_add_vm_test(socketcan_vm
    PROGS ${ROBOTENIS_CANSEND}
    COMMANDS $<TARGET_FILE:test_socketcan> -v)
endif()
