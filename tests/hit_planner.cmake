# The hit planner (firmware/game/hit_planner): returns planned from serves, checked by the fine flight.
robotenis_add_test(test_hit_planner SOURCES test_hit_planner.cpp
  LIBS robotenis_firmware robotenis_alloc_counter robotenis_warnings LABELS core)
