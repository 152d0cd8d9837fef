# The control core: allocation-free, exception-free, OS-free. The same code runs
# on the board and in the host simulation.
add_library(robotenis_firmware STATIC
  core/status.cpp
  comm/target_protocol.cpp
  params/robot_params.cpp
  drive/drive_port.cpp
  kinematics/kinematics.cpp
  dynamics/inverse_dynamics.cpp
  trajectory/trajectory.cpp
  trajectory/motion_path.cpp
  trajectory/path_stop.cpp
  control/control_law.cpp
  control/loop_stability.cpp
  control/drive_model.cpp
  supervision/supervisor.cpp
  supervision/excursion_monitor.cpp
  supervision/feedback_plausibility.cpp
  controller/controller_config.cpp
  controller/feedback_estimator.cpp
  controller/reference_generator.cpp
  controller/joint_reference.cpp
  controller/sequencer.cpp
  controller/stop_planner.cpp
  controller/controller.cpp
  planning/poly_segment.cpp
  planning/pass_through.cpp
  planning/pass_through_motion.cpp
  planning/time_scale.cpp
  planning/feasibility.cpp
  planning/target.cpp
  planning/target_planner.cpp
  game/scene.cpp
  game/ball.cpp
  game/camera.cpp
  game/hit_planner.cpp
  game/ball_estimator.cpp
  game/player.cpp
  scheduler/scheduler.cpp
)
target_include_directories(robotenis_firmware PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(robotenis_firmware PUBLIC Eigen3::Eigen PRIVATE robotenis_warnings)
# EIGEN_NO_MALLOC makes any heap use by Eigen an assertion failure (in builds
# with assertions: Debug, and the sanitizer build `make asan`).
target_compile_definitions(robotenis_firmware PUBLIC EIGEN_NO_MALLOC EIGEN_MPL2_ONLY)
target_compile_options(robotenis_firmware PRIVATE -fno-exceptions -fno-rtti)
