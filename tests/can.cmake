# The CAN bus layer: frame arithmetic and the in-process bus on the host; the
# SocketCAN backend on a real vcan interface inside a small QEMU VM (label vm).
robotenis_add_test(test_can_frame
  SOURCES test_can_frame.cpp
  LIBS robotenis_can robotenis_warnings)

robotenis_add_test(test_memory_bus
  SOURCES test_memory_bus.cpp
  LIBS robotenis_can robotenis_warnings)
