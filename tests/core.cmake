# Unit tests of the control core: kinematics, dynamics, trajectories, control law.
# Each suite checks the firmware against derivations of its own (tests/support/
# reference_dynamics.*: virtual-power dynamics, half-angle inverse kinematics),
# finite differences and physical laws, never the same formula twice.

add_library(robotenis_reference_model STATIC support/reference_dynamics.cpp)
target_include_directories(robotenis_reference_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(robotenis_reference_model PUBLIC robotenis_firmware PRIVATE robotenis_warnings)

robotenis_add_test(test_kinematics
  SOURCES test_kinematics.cpp
  LIBS robotenis_reference_model robotenis_firmware robotenis_warnings
  LABELS core)

robotenis_add_test(test_dynamics
  SOURCES test_dynamics.cpp
  LIBS robotenis_reference_model robotenis_firmware robotenis_warnings
  LABELS core)

robotenis_add_test(test_trajectory
  SOURCES test_trajectory.cpp
  LIBS robotenis_reference_model robotenis_firmware robotenis_warnings
  LABELS core)

robotenis_add_test(test_control_law
  SOURCES test_control_law.cpp
  LIBS robotenis_firmware robotenis_warnings
  LABELS core)

# What the controller knows of its drives beyond eq. (10): the PI's integral, the gear's wind-up.
robotenis_add_test(test_drive_model
  SOURCES test_drive_model.cpp
  LIBS robotenis_firmware robotenis_warnings
  LABELS core)
