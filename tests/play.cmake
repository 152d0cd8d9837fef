# The game in the simulation: the scene file, a handful of serves end to end, determinism.
robotenis_add_test(test_play SOURCES test_play.cpp LIBS robotenis_game robotenis_cli robotenis_config robotenis_warnings LABELS sim)
target_compile_definitions(test_play PRIVATE ROBOTENIS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
