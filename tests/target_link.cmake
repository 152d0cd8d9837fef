# The target protocol (firmware/comm/target_protocol.*): framing, CRC, field checks, sequence rule.
robotenis_add_test(test_target_protocol SOURCES test_target_protocol.cpp LIBS robotenis_firmware robotenis_warnings
                   LABELS core)
