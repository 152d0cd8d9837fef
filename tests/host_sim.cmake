# Suites of the host simulation: the plant (physics checked against laws and
# independent derivations) and the in-process drives (DrivePort timing).
robotenis_add_test(test_plant
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_plant.cpp
  LIBS robotenis_host_sim robotenis_warnings
  LABELS host_sim)
robotenis_add_test(test_direct_drives
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_direct_drives.cpp
  LIBS robotenis_host_sim robotenis_warnings
  LABELS host_sim)
