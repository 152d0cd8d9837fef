# The boundary-condition segments and the pass-through planner (firmware/planning).
robotenis_add_test(test_planning SOURCES test_planning.cpp LIBS robotenis_firmware robotenis_warnings LABELS core)

# The pass-through plan as a MotionPath, path validation, and the paper's motion flown.
robotenis_add_test(test_pass_through_motion SOURCES test_pass_through_motion.cpp
  LIBS robotenis_simulation robotenis_config robotenis_warnings LABELS sim)
target_compile_definitions(test_pass_through_motion PRIVATE ROBOTENIS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# The torque check before a motion is accepted, and --time-scale auto.
robotenis_add_test(test_time_scale SOURCES test_time_scale.cpp
  LIBS robotenis_firmware robotenis_config robotenis_warnings LABELS core)
target_compile_definitions(test_time_scale PRIVATE ROBOTENIS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# Run-time targets: the planner (through the target, back to rest at the ready point, validated).
robotenis_add_test(test_target_planner SOURCES test_target_planner.cpp LIBS robotenis_firmware robotenis_warnings
  LABELS core)
