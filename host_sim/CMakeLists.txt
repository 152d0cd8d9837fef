# The software plant of the host-in-the-loop simulation and the in-process
# drives that connect it to the control core's DrivePort.
add_library(robotenis_host_sim STATIC
  plant.cpp
  direct_drives.cpp
)
target_include_directories(robotenis_host_sim PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(robotenis_host_sim PUBLIC robotenis_firmware PRIVATE robotenis_warnings)

# Simulated CiA 402 drives on a CAN bus.
add_subdirectory(canopen)

# The simulated robot as a controller sees it (in-process drives or the CAN
# stack, and robotenis-plant's peer on real buses), and the lock-step
# simulation: the controller stack against it. The wall clock is injected.
add_library(robotenis_simulation STATIC drive_side.cpp simulation.cpp fault_matrix.cpp)
target_link_libraries(robotenis_simulation PUBLIC robotenis_host_sim robotenis_sim_canopen robotenis_canopen robotenis_system
                      PRIVATE robotenis_warnings)

# MuJoCo as the independent multibody reference (issue 11).
if(ROBOTENIS_MUJOCO)
  add_subdirectory(mujoco)
endif()
