# The fault matrix (host_sim/fault_matrix.hpp), run once per binary (~10 s).
# test_fault_matrix checks its shape, the detection of each fault and the
# physics of the continues; fault_matrix_property checks that every cell ends
# in a controlled stop or a reasoned continue with no limit touched, except the
# listed cells where a drive no longer obeys (reported uncontrolled with their
# reason). On by default; -DROBOTENIS_FAULT_MATRIX_PROPERTY=OFF disables it.
option(ROBOTENIS_FAULT_MATRIX_PROPERTY "Run the fault matrix's property test (every cell controlled)" ON)
add_executable(test_fault_matrix ${CMAKE_CURRENT_LIST_DIR}/test_fault_matrix.cpp)
target_link_libraries(test_fault_matrix PRIVATE robotenis_test_main robotenis_simulation robotenis_config
                      robotenis_warnings)
set_target_properties(test_fault_matrix PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_test(NAME test_fault_matrix COMMAND test_fault_matrix -c -sg FaultMatrix)
add_test(NAME fault_matrix_property COMMAND test_fault_matrix -c -sg FaultMatrixProperty)
# Label matrix: `make asan` leaves them out (184 simulated runs each, more than
# its timeout under AddressSanitizer); the code they drive runs there in
# test_stop_sim, test_sim_can and test_recovery.
set_tests_properties(test_fault_matrix fault_matrix_property PROPERTIES TIMEOUT 240 LABELS "sim;matrix")
if(NOT ROBOTENIS_FAULT_MATRIX_PROPERTY)
  set_tests_properties(fault_matrix_property PROPERTIES DISABLED TRUE)
endif()
