# What talks to the OS: the Linux monotonic clock, the real-time periodic loop
# and signals. The programs that use them live in tools/.
add_library(robotenis_platform STATIC linux/monotonic_clock.cpp linux/realtime.cpp)
target_include_directories(robotenis_platform PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(robotenis_platform PUBLIC robotenis_firmware PRIVATE robotenis_warnings)
