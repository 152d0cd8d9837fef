# The programs, at the top of the layers (firmware <- drivers <- host_sim,
# platform, config <- tools): the robotenis command line, the board's
# robotenis-fw and its bench peer robotenis-plant, and the benchmark.

# What the three programs share: run_cli (one error line, exit 2 on bad
# input), output and interface checks, the plant's options.
add_library(robotenis_cli STATIC
  cli/cli_main.cpp
  cli/cli_common.cpp
  cli/plant_cli.cpp
  cli/scene_file.cpp)
target_include_directories(robotenis_cli PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(robotenis_cli PUBLIC robotenis_config robotenis_host_sim robotenis_world CLI11::CLI11
                      PRIVATE robotenis_tomlplusplus robotenis_warnings)

# Identification of the masses and inertias from a logged run (robotenis identify).
add_library(robotenis_identify STATIC identify/identify.cpp)
target_include_directories(robotenis_identify PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(robotenis_identify PUBLIC robotenis_firmware PRIVATE robotenis_config robotenis_warnings)

add_executable(robotenis
  robotenis/main.cpp
  robotenis/cmd_kinematics.cpp
  robotenis/cmd_dynamics.cpp
  robotenis/cmd_sim.cpp
  robotenis/outputs.cpp
  robotenis/cmd_play.cpp
  robotenis/cmd_check.cpp
  robotenis/cmd_send_target.cpp
  robotenis/cmd_verify.cpp
  robotenis/cmd_identify.cpp)
target_link_libraries(robotenis PRIVATE robotenis_identify robotenis_target_link robotenis_cli robotenis_config robotenis_game robotenis_simulation robotenis_platform
                      nlohmann_json::nlohmann_json robotenis_warnings)
target_compile_definitions(robotenis PRIVATE ROBOTENIS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
if(ROBOTENIS_MUJOCO)  # robotenis verify --mujoco
  target_link_libraries(robotenis PRIVATE robotenis_mujoco)
  target_compile_definitions(robotenis PRIVATE ROBOTENIS_HAVE_MUJOCO=1)
endif()

# The firmware as a Linux real-time process on a SocketCAN bus, with its
# operator link (UDP commands and SIGUSR1; a receiver thread).
find_package(Threads REQUIRED)
add_library(robotenis_udp STATIC fw/udp_socket.cpp)
target_include_directories(robotenis_udp PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(robotenis_udp PUBLIC robotenis_firmware PRIVATE robotenis_warnings)

add_library(robotenis_operator_link STATIC fw/operator_link.cpp)
target_include_directories(robotenis_operator_link PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(robotenis_operator_link PUBLIC robotenis_firmware robotenis_udp Threads::Threads PRIVATE robotenis_warnings)
# Run-time targets over UDP (firmware/comm/target_protocol.*; a receiver thread).
add_library(robotenis_target_link STATIC fw/target_link.cpp)
target_include_directories(robotenis_target_link PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(robotenis_target_link PUBLIC robotenis_firmware robotenis_udp Threads::Threads PRIVATE robotenis_warnings)

# The game on the board: the player fed by detections over the target link.
add_library(robotenis_board_player STATIC fw/board_player.cpp)
target_include_directories(robotenis_board_player PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(robotenis_board_player PUBLIC robotenis_target_link robotenis_system PRIVATE robotenis_warnings)

# robotenis-fw --log: every tick's telemetry as CSV, written by a thread of its own.
add_library(robotenis_run_log STATIC fw/run_log.cpp)
target_include_directories(robotenis_run_log PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(robotenis_run_log PUBLIC robotenis_firmware Threads::Threads PRIVATE robotenis_warnings)

# The board's self-checks (--latency-test, --preflight).
add_library(robotenis_board_checks STATIC fw/board_checks.cpp fw/ip_link.cpp)
target_include_directories(robotenis_board_checks PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(robotenis_board_checks PUBLIC robotenis_platform robotenis_config robotenis_socketcan robotenis_cli
                      PRIVATE nlohmann_json::nlohmann_json robotenis_warnings)
add_executable(robotenis-fw fw/fw_main.cpp)
target_link_libraries(robotenis-fw PRIVATE robotenis_board_player robotenis_board_checks robotenis_operator_link robotenis_target_link robotenis_run_log robotenis_cli robotenis_config robotenis_system robotenis_canopen
                      robotenis_socketcan robotenis_platform nlohmann_json::nlohmann_json robotenis_warnings)

# Simulated CiA 402 drives and the plant on a SocketCAN bus.
add_executable(robotenis-plant plant/plant_main.cpp)
target_link_libraries(robotenis-plant PRIVATE robotenis_cli robotenis_config robotenis_simulation robotenis_socketcan
                      robotenis_platform nlohmann_json::nlohmann_json robotenis_warnings)

add_subdirectory(bench)

# One operator command to a running robotenis-fw (UDP), for operators and the VM tests.
add_executable(robotenis-fwcmd fw/fwcmd_main.cpp)
target_link_libraries(robotenis-fwcmd PRIVATE robotenis_cli robotenis_warnings)
