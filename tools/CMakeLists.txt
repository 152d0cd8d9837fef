# The motion shipped with the project, compiled in so `robotenis sim` runs without files.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/data/motion-tabletennis.csv ROBOTENIS_TABLETENNIS_CSV)
configure_file(robotenis/builtin_motion.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/builtin_motion.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS data/motion-tabletennis.csv)

# What the command line and the simulation share: robot and motion files.
add_library(robotenis_tools STATIC
  robotenis/robot_file.cpp
  robotenis/motion_file.cpp
  robotenis/cli_common.cpp
  robotenis/cli_main.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/builtin_motion.cpp)
target_include_directories(robotenis_tools PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/robotenis)
target_link_libraries(robotenis_tools PUBLIC robotenis_firmware CLI11::CLI11 PRIVATE robotenis_tomlplusplus robotenis_warnings)

add_executable(robotenis
  robotenis/main.cpp
  robotenis/cmd_kinematics.cpp
  robotenis/cmd_dynamics.cpp
  robotenis/cmd_sim.cpp
  robotenis/plant_cli.cpp)
target_link_libraries(robotenis PRIVATE robotenis_tools robotenis_simulation CLI11::CLI11 robotenis_warnings)
target_compile_definitions(robotenis PRIVATE ROBOTENIS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

add_subdirectory(bench)
