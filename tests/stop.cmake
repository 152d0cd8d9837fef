# The loop's stability bounds and the stops (after core.cmake: it uses the
# reference model defined there).
robotenis_add_test(test_loop_stability
  SOURCES test_loop_stability.cpp
  LIBS robotenis_reference_model robotenis_firmware robotenis_warnings
  LABELS core)

robotenis_add_test(test_path_stop
  SOURCES test_path_stop.cpp
  LIBS robotenis_firmware robotenis_warnings
  LABELS core)

# Flown on the simulated robot (host_sim): the stability boundary measured,
# every probed stop measured.
robotenis_add_test(test_stop_sim SOURCES test_stop_sim.cpp
  LIBS robotenis_simulation robotenis_config robotenis_warnings LABELS sim)
