# The game's firmware side (firmware/game).

# The ball estimator on simulated serves: triangulation, convergence, NEES, bounce, dropouts, gate, prediction.
robotenis_add_test(test_ball_estimator SOURCES test_ball_estimator.cpp
  LIBS robotenis_firmware robotenis_alloc_counter robotenis_warnings LABELS core)
