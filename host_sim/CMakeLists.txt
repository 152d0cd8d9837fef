# The software plant of the host-in-the-loop simulation and the in-process
# drives that connect it to the control core's DrivePort.
add_library(robotenis_host_sim STATIC
  plant.cpp
  direct_drives.cpp
)
target_include_directories(robotenis_host_sim PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(robotenis_host_sim PUBLIC robotenis_firmware PRIVATE robotenis_warnings)

# The lock-step simulation: the controller and its scheduler against the plant.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/canopen/CMakeLists.txt)
  add_subdirectory(canopen)
endif()

add_library(robotenis_simulation STATIC simulation.cpp)
target_link_libraries(robotenis_simulation PUBLIC robotenis_host_sim robotenis_sim_canopen robotenis_canopen robotenis_platform
                      PRIVATE robotenis_warnings)
