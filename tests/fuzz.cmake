# The fuzz harnesses (tests/fuzz/fuzz_<name>.cpp, one LLVMFuzzerTestOneInput
# each) and their committed corpora (tests/fuzz/<name>/).
#
# In every build, replay_<name> links a harness with a small main that feeds
# it each file of its corpus once, and CTest runs it (fuzz_replay_<name>):
# every seed and every input that once broke a property stays a regression
# test of `make test`, without libFuzzer.
#
# With -DROBOTENIS_FUZZ=ON (clang, `make fuzz`, build/fuzz/), fuzz_<name> is
# the libFuzzer binary of the same harness; tools/fuzz.sh runs them.
set(ROBOTENIS_FUZZ_DIR ${CMAKE_CURRENT_LIST_DIR}/fuzz)

# robotenis_add_fuzz_harness(NAME LIBS lib...)
function(robotenis_add_fuzz_harness name)
  cmake_parse_arguments(H "" "" "LIBS" ${ARGN})
  set(src ${ROBOTENIS_FUZZ_DIR}/fuzz_${name}.cpp)
  add_executable(replay_${name} ${src} ${ROBOTENIS_FUZZ_DIR}/replay_main.cpp)
  target_include_directories(replay_${name} PRIVATE ${ROBOTENIS_FUZZ_DIR} ${CMAKE_SOURCE_DIR})
  target_link_libraries(replay_${name} PRIVATE ${H_LIBS} robotenis_warnings)
  set_target_properties(replay_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  add_test(NAME fuzz_replay_${name} COMMAND replay_${name} ${ROBOTENIS_FUZZ_DIR}/${name})
  set_tests_properties(fuzz_replay_${name} PROPERTIES TIMEOUT 300 LABELS "unit;fuzz")
  if(ROBOTENIS_FUZZ)
    add_executable(fuzz_${name} ${src})
    target_include_directories(fuzz_${name} PRIVATE ${ROBOTENIS_FUZZ_DIR} ${CMAKE_SOURCE_DIR})
    target_link_libraries(fuzz_${name} PRIVATE ${H_LIBS} robotenis_warnings)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
    add_dependencies(fuzz_harnesses fuzz_${name})
  endif()
endfunction()

if(ROBOTENIS_FUZZ)
  add_custom_target(fuzz_harnesses)
endif()
robotenis_add_fuzz_harness(motion_file LIBS robotenis_config)
robotenis_add_fuzz_harness(robot_toml LIBS robotenis_config robotenis_canopen)
robotenis_add_fuzz_harness(can_frame LIBS robotenis_canopen)
robotenis_add_fuzz_harness(cia402_master LIBS robotenis_canopen robotenis_sim_canopen)
robotenis_add_fuzz_harness(sdo_client LIBS robotenis_canopen)
robotenis_add_fuzz_harness(simulated_drive LIBS robotenis_sim_canopen robotenis_canopen)
robotenis_add_fuzz_harness(drive_setup LIBS robotenis_config robotenis_canopen)
robotenis_add_fuzz_harness(target_protocol LIBS robotenis_firmware)
robotenis_add_fuzz_harness(scene_toml LIBS robotenis_cli robotenis_config)
robotenis_add_fuzz_harness(identify_log LIBS robotenis_identify)
