# Drivers: the CAN bus layer (frame, in-process bus, SocketCAN backend) and the
# protocols built on it. All but the SocketCAN backend follow the firmware
# rules (no OS header, no heap, no exceptions, no RTTI), checked by the purity
# test (tools/check_firmware_purity.sh); only the SocketCAN backend touches the
# operating system.

# Frame arithmetic and the in-process bus: OS-free and heap-free, used by the
# firmware build, the simulator and the tests.
add_library(robotenis_can STATIC
  can/can_frame.cpp
  can/memory_bus.cpp
)
target_include_directories(robotenis_can PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(robotenis_can PUBLIC robotenis_firmware PRIVATE robotenis_warnings)
target_compile_options(robotenis_can PRIVATE -fno-exceptions -fno-rtti)
if(ROBOTENIS_SANITIZE)
  # UBSan's vptr check needs the typeinfo that -fno-rtti leaves out.
  target_compile_options(robotenis_can PUBLIC -fno-sanitize=vptr)
endif()

# The SocketCAN backend: the one place that includes <linux/can.h>.
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_library(robotenis_socketcan STATIC can/socketcan_bus.cpp)
  target_link_libraries(robotenis_socketcan PUBLIC robotenis_can PRIVATE robotenis_warnings)
  target_compile_options(robotenis_socketcan PRIVATE -fno-exceptions -fno-rtti)
endif()

add_subdirectory(canopen)
