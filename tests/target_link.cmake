# The target protocol (firmware/comm/target_protocol.*): framing, CRC, field checks, sequence rule.
robotenis_add_test(test_target_protocol SOURCES test_target_protocol.cpp LIBS robotenis_firmware robotenis_warnings
                   LABELS core)

# The target link over the loopback interface against a consumer thread on the tick side: a stand-in,
# then the controller stack in the target mode on the in-memory CAN bus with simulated drives.
# Label tsan: also run by `make tsan`.
robotenis_add_test(test_target_link SOURCES test_target_link.cpp LIBS robotenis_target_link robotenis_simulation robotenis_warnings
                   LABELS tsan)
# robotenis send-target against the link: its exit statuses and its stream.
add_dependencies(test_target_link robotenis)
target_compile_definitions(test_target_link PRIVATE ROBOTENIS_CLI_PATH="$<TARGET_FILE:robotenis>")
# The game on the board's interfaces: serves whose camera detections come over loopback UDP to
# the player on the controller stack (in-memory CAN bus, simulated drives), returned.
robotenis_add_test(test_play_link SOURCES test_play_link.cpp LIBS robotenis_board_player robotenis_simulation robotenis_world
                   robotenis_warnings LABELS sim)
