# MuJoCo as the independent multibody reference (issue 11 section 1): the
# robot file as an MJCF model, and MuJoCo's inverse dynamics of the closed-loop
# robot beside the project's. Built only with ROBOTENIS_MUJOCO (MuJoCo found).
add_library(robotenis_mujoco STATIC
  mjcf.cpp
  mujoco_robot.cpp
  mujoco_plant.cpp
  torque_comparison.cpp)
target_include_directories(robotenis_mujoco PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(robotenis_mujoco PUBLIC robotenis_host_sim robotenis_firmware mujoco::mujoco PRIVATE robotenis_warnings)
