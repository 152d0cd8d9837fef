# What the programs read: the robot file, the motion file (and the built-in
# table-tennis motion), and the strict parsing of what users type. Host side
# (std::string, toml++); every loader returns a Result.
file(READ ${CMAKE_SOURCE_DIR}/tools/data/motion-tabletennis.csv ROBOTENIS_TABLETENNIS_CSV)
configure_file(builtin_motion.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/builtin_motion.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tools/data/motion-tabletennis.csv)

add_library(robotenis_config STATIC
  parse.cpp
  robot_file.cpp
  toml_guard.cpp
  toml_schema.cpp
  motion_file.cpp
  motion_request.cpp
  drive_setup_file.cpp
  targets_file.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/builtin_motion.cpp)
target_include_directories(robotenis_config PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(robotenis_config PUBLIC robotenis_firmware PRIVATE robotenis_canopen robotenis_tomlplusplus robotenis_warnings)
