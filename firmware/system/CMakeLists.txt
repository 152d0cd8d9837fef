# The one assembly of the control core (Controller + Scheduler on a DrivePort
# and a Clock). Firmware rules: no OS header, no heap, no exceptions.
add_library(robotenis_system STATIC controller_stack.cpp)
target_link_libraries(robotenis_system PUBLIC robotenis_firmware PRIVATE robotenis_warnings)
target_compile_options(robotenis_system PRIVATE -fno-exceptions -fno-rtti)
