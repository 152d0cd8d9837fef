# The simulated world of the game: the ball's flight and contacts against
# closed forms, the serve launcher, the cameras' statistics, reachability.
robotenis_add_test(test_ball_world
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_ball_world.cpp
  LIBS robotenis_world robotenis_warnings
  LABELS sim)
