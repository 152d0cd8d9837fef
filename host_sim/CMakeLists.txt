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

# The simulated world of the table-tennis game: the serve launcher, the ball
# with its table, net and paddle contacts and the game's events, the cameras.
add_library(robotenis_world STATIC world/serve.cpp world/ball_world.cpp world/cameras.cpp)
target_include_directories(robotenis_world PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(robotenis_world PUBLIC robotenis_firmware PRIVATE robotenis_warnings)

# The game in the simulation (robotenis play): the world and the firmware's
# player against the controller in the target mode.
add_library(robotenis_game STATIC game.cpp)
target_link_libraries(robotenis_game PUBLIC robotenis_simulation robotenis_world PRIVATE robotenis_warnings)

# MuJoCo as the independent multibody reference (issue 11).
if(ROBOTENIS_MUJOCO)
  add_subdirectory(mujoco)
endif()
