robotenis_add_test(test_simulation SOURCES test_simulation.cpp
  LIBS robotenis_simulation robotenis_config robotenis_platform robotenis_alloc_counter robotenis_warnings LABELS sim)
robotenis_add_test(test_controller SOURCES test_controller.cpp LIBS robotenis_firmware robotenis_warnings LABELS core)
# Identification of the masses and inertias from a logged run (robotenis identify).
robotenis_add_test(test_identify SOURCES test_identify.cpp
  LIBS robotenis_identify robotenis_run_log robotenis_simulation robotenis_config robotenis_warnings LABELS sim)

# The controller against the realistic plant (PI drives, current lag, elastic gears with backlash, ...).
robotenis_add_test(test_realistic_plant SOURCES test_realistic_plant.cpp
  LIBS robotenis_simulation robotenis_config robotenis_warnings LABELS sim)
target_compile_definitions(test_realistic_plant PRIVATE ROBOTENIS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
