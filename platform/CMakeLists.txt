# What drives the tick and talks to the OS: the Linux clock, the real-time
# periodic loop and signals; the firmware process and its bench peer.
add_library(robotenis_platform STATIC linux/monotonic_clock.cpp linux/realtime.cpp)
target_include_directories(robotenis_platform PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(robotenis_platform PUBLIC robotenis_firmware PRIVATE robotenis_warnings)

if(TARGET robotenis_socketcan AND TARGET robotenis_canopen)
  add_executable(robotenis-fw fw_main.cpp)
  target_link_libraries(robotenis-fw PRIVATE robotenis_platform robotenis_canopen robotenis_socketcan robotenis_tools
                        CLI11::CLI11 robotenis_warnings)
endif()

if(TARGET robotenis_socketcan AND TARGET robotenis_sim_canopen)
  add_executable(robotenis-plant plant_main.cpp ${CMAKE_SOURCE_DIR}/tools/robotenis/plant_cli.cpp)
  target_link_libraries(robotenis-plant PRIVATE robotenis_platform robotenis_sim_canopen robotenis_socketcan robotenis_tools
                        CLI11::CLI11 robotenis_warnings)
endif()
