# firmware/ stays free of OS headers, heap and exceptions.
add_test(NAME firmware_purity COMMAND ${CMAKE_SOURCE_DIR}/tools/check_firmware_purity.sh ${CMAKE_SOURCE_DIR})
