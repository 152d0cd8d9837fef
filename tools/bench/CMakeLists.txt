# `make bench`: timings of the control core (and, when built, of the simulation).
add_executable(robotenis_bench bench_core.cpp)
target_link_libraries(robotenis_bench PRIVATE robotenis_simulation robotenis_tools robotenis_warnings)
