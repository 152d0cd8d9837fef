# The boundary-condition segments and the pass-through planner (firmware/planning).
robotenis_add_test(test_planning SOURCES test_planning.cpp LIBS robotenis_firmware robotenis_warnings LABELS core)
