robotenis_add_test(test_cli SOURCES test_cli.cpp LIBS robotenis_firmware nlohmann_json::nlohmann_json)
add_dependencies(test_cli robotenis robotenis-fw robotenis-plant)
target_compile_definitions(test_cli PRIVATE
  ROBOTENIS_CLI_PATH="$<TARGET_FILE:robotenis>"
  ROBOTENIS_FW_PATH="$<TARGET_FILE:robotenis-fw>"
  ROBOTENIS_PLANT_PATH="$<TARGET_FILE:robotenis-plant>"
  ROBOTENIS_DATA_DIR="${CMAKE_SOURCE_DIR}/tools/data")
