# What talks to the OS: the Linux monotonic clock, the real-time periodic loop
# and signals, the latency self-test and the board's preflight check. The
# programs that use them live in tools/.
find_package(Threads REQUIRED)
add_library(robotenis_platform STATIC
  linux/monotonic_clock.cpp
  linux/realtime.cpp
  linux/latency_test.cpp
  linux/preflight.cpp
  linux/drive_probe.cpp)
target_include_directories(robotenis_platform PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(robotenis_platform PUBLIC robotenis_firmware robotenis_canopen Threads::Threads
                      PRIVATE robotenis_warnings)
