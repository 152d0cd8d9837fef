# MuJoCo as the independent multibody reference (host_sim/mujoco, issue 11):
# the MJCF against the robot file, its forward kinematics, its torques against
# the project's inverse dynamics, and `robotenis verify --mujoco`. Only when
# MuJoCo is found (ROBOTENIS_MUJOCO).
if(ROBOTENIS_MUJOCO)
  robotenis_add_test(test_mujoco SOURCES test_mujoco.cpp
    LIBS robotenis_mujoco robotenis_config robotenis_alloc_counter nlohmann_json::nlohmann_json robotenis_warnings LABELS sim)
  # MuJoCo keeps allocations of its own past a test (its parser): CppUTest's leak check is off
  # where the allocation counter owns operator new.
  add_dependencies(test_mujoco robotenis)
  target_compile_definitions(test_mujoco PRIVATE ROBOTENIS_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    ROBOTENIS_CLI_PATH="$<TARGET_FILE:robotenis>")
endif()
