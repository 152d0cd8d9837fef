# The error vocabulary of firmware/core: propagation, context and formatting.
robotenis_add_test(test_status SOURCES test_status.cpp LIBS robotenis_firmware robotenis_warnings LABELS core)
