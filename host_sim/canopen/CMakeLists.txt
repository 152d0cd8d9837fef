# Simulated CiA 402 drives on the in-process CAN bus, and their wiring to the
# software plant (robotenis sim --bus can). Independent of drivers/canopen/:
# the simulated drives and the master check each other.
add_library(robotenis_sim_canopen STATIC
  simulated_drive.cpp
  simulated_drive_bus.cpp
)
target_include_directories(robotenis_sim_canopen PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(robotenis_sim_canopen PUBLIC robotenis_can robotenis_host_sim PRIVATE robotenis_warnings)
