# The firmware rules (no OS header, no heap, no exceptions) for firmware/,
# drivers/canopen/ and the OS-free CAN layer (drivers/can/ but SocketCAN).
add_test(NAME firmware_purity COMMAND ${CMAKE_SOURCE_DIR}/tools/check_firmware_purity.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(firmware_purity PROPERTIES LABELS "unit;script")
