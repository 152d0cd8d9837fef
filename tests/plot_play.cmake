# The pictures of `robotenis play` (tools/plot_play.py) from a synthetic play log: the PNGs and
# the GIF are written and decode, and bad input exits 2 naming the column and line. Run with
# Debian's python3, as `robotenis` runs the plotting scripts (python3-matplotlib, -numpy, -pil).
add_test(NAME plot_play COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/test_plot_play.py
         --tool ${CMAKE_SOURCE_DIR}/tools/plot_play.py --out ${CMAKE_BINARY_DIR}/tests/plot_play)
set_tests_properties(plot_play PROPERTIES LABELS "tools;script" TIMEOUT 300)
