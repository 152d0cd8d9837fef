# The CANopen layer of the drive bus: the codec, units and SDO client
# (test_canopen_codec), the CiA 402 master against three simulated drives on
# the in-memory bus (test_canopen_master), and no allocation on the cyclic
# path (test_canopen_alloc, with the allocation counter).
robotenis_add_test(test_canopen_codec
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_canopen_codec.cpp
  LIBS robotenis_canopen robotenis_warnings
  LABELS unit)

robotenis_add_test(test_canopen_master
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_canopen_master.cpp
  LIBS robotenis_canopen robotenis_sim_canopen robotenis_warnings
  LABELS unit)

robotenis_add_test(test_canopen_alloc
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_canopen_alloc.cpp
  LIBS robotenis_canopen robotenis_sim_canopen robotenis_alloc_counter robotenis_warnings
  LABELS unit)

# The drives' set-up as data: one write's checks and the file that holds them.
robotenis_add_test(test_drive_setup
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_drive_setup.cpp
  LIBS robotenis_config robotenis_canopen robotenis_warnings
  LABELS unit)
