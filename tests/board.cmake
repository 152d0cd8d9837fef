# The Linux board's self-checks: latency statistics, preflight and the drive probe.
robotenis_add_test(test_board
  SOURCES test_board.cpp
  LIBS robotenis_board_checks robotenis_platform robotenis_simulation robotenis_can robotenis_warnings)
