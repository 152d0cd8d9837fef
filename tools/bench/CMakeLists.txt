# `make bench`: timings of the control core and of the simulation.
add_executable(robotenis_bench bench_core.cpp)
target_link_libraries(robotenis_bench PRIVATE robotenis_cli robotenis_game robotenis_simulation robotenis_config robotenis_platform
                      nlohmann_json::nlohmann_json robotenis_warnings)
if(ROBOTENIS_MUJOCO)  # the performance peer: MuJoCo's inverse dynamics and step beside the project's
  target_link_libraries(robotenis_bench PRIVATE robotenis_mujoco)
  target_compile_definitions(robotenis_bench PRIVATE ROBOTENIS_HAVE_MUJOCO=1)
endif()
