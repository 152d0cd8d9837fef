# No #include runs upward across the layers: firmware <- drivers <- host_sim,
# platform, config <- tools (and no JSON, TOML or CLI library below tools/).
add_test(NAME layers COMMAND ${CMAKE_SOURCE_DIR}/tools/check_layers.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(layers PROPERTIES LABELS "unit;script")
