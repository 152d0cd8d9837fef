# The firmware on a Cortex-M7 (platform/mcu/, tools/mcu/): the host side of
# the golden vectors, host tests of the MCU's own code, and the CTest tests
# (label `mcu`) that cross-build the images and run them under QEMU's
# mps2-an500, and check the NUCLEO-H743ZI's images (which need the board to run). Without the Arm toolchain or QEMU those fail, naming the
# packages to install (tools/install-deps.sh).

# make_golden: the host build's results for the golden vectors.
add_executable(make_golden ${CMAKE_SOURCE_DIR}/tools/mcu/make_golden.cpp
                           ${CMAKE_SOURCE_DIR}/platform/mcu/golden/golden_cases.cpp)
target_include_directories(make_golden PRIVATE ${CMAKE_SOURCE_DIR}/platform/mcu)
target_link_libraries(make_golden PRIVATE robotenis_firmware robotenis_warnings)
set_target_properties(make_golden PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# pil_plant: the host side of the processor-in-the-loop run (plant and simulated drives).
add_executable(pil_plant ${CMAKE_SOURCE_DIR}/tools/mcu/pil_plant.cpp ${CMAKE_SOURCE_DIR}/platform/mcu/can/slcan.cpp)
target_include_directories(pil_plant PRIVATE ${CMAKE_SOURCE_DIR}/platform/mcu)
target_link_libraries(pil_plant PRIVATE robotenis_host_sim robotenis_sim_canopen robotenis_canopen robotenis_can
                      robotenis_warnings)
set_target_properties(pil_plant PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

robotenis_add_test(test_mcu_format
  SOURCES mcu/test_mcu_format.cpp ${CMAKE_SOURCE_DIR}/platform/mcu/common/format.cpp
  LIBS robotenis_warnings LABELS "unit;mcu")
target_include_directories(test_mcu_format PRIVATE ${CMAKE_SOURCE_DIR}/platform/mcu)

robotenis_add_test(test_mcu_slcan
  SOURCES mcu/test_slcan.cpp ${CMAKE_SOURCE_DIR}/platform/mcu/can/slcan.cpp
  LIBS robotenis_can robotenis_warnings LABELS "unit;mcu")
target_include_directories(test_mcu_slcan PRIVATE ${CMAKE_SOURCE_DIR}/platform/mcu ${CMAKE_SOURCE_DIR})

# The FDCAN backend's message-RAM encoding and bit timing (nucleo-h743zi) against RM0433's layout.
robotenis_add_test(test_fdcan
  SOURCES test_fdcan.cpp ${CMAKE_SOURCE_DIR}/platform/mcu/can/fdcan_layout.cpp
  LIBS robotenis_can robotenis_warnings LABELS "unit;mcu")
target_include_directories(test_fdcan PRIVATE ${CMAKE_SOURCE_DIR}/platform/mcu ${CMAKE_SOURCE_DIR})

# The FDCAN backend's register side against memory standing in for FDCAN1 and its message RAM.
robotenis_add_test(test_fdcan_bus
  SOURCES test_fdcan_bus.cpp ${CMAKE_SOURCE_DIR}/platform/mcu/can/fdcan_bus.cpp
          ${CMAKE_SOURCE_DIR}/platform/mcu/can/fdcan_layout.cpp
  LIBS robotenis_can robotenis_warnings LABELS "unit;mcu")
target_include_directories(test_fdcan_bus PRIVATE ${CMAKE_SOURCE_DIR}/platform/mcu ${CMAKE_SOURCE_DIR})

# The firmware's purity rules over the MCU's own code (no toolchain needed).
add_test(NAME mcu_purity COMMAND ${CMAKE_SOURCE_DIR}/tools/mcu/check_purity.sh)
set_tests_properties(mcu_purity PROPERTIES LABELS "mcu;unit" TIMEOUT 60)

# The images are cross-built by tools/mcu/build.sh into build/mcu/ beside
# the host build (not in the sanitizer build: its host objects are not the
# reference the images are compared with).
if(NOT ROBOTENIS_SANITIZE)
  get_filename_component(ROBOTENIS_MCU_BUILD_DIR ${CMAKE_BINARY_DIR}/../mcu ABSOLUTE)
  set(ROBOTENIS_MCU_BUILD_DIR ${ROBOTENIS_MCU_BUILD_DIR} CACHE PATH "Where the MCU images are built")
  set(_mcu_images ${ROBOTENIS_MCU_BUILD_DIR}/mps2-an500)

  add_test(NAME mcu_build COMMAND ${CMAKE_SOURCE_DIR}/tools/mcu/build.sh ${CMAKE_BINARY_DIR} ${ROBOTENIS_MCU_BUILD_DIR})
  set_tests_properties(mcu_build PROPERTIES FIXTURES_SETUP mcu_images LABELS mcu TIMEOUT 900)

  add_test(NAME mcu_no_heap COMMAND ${CMAKE_SOURCE_DIR}/tools/mcu/check_image.sh
           ${_mcu_images}/robotenis-fw.elf ${_mcu_images}/robotenis-golden.elf ${_mcu_images}/robotenis-slcan-link.elf
           ${_mcu_images}/robotenis-pil.elf ${_mcu_images}/robotenis-pil-short.elf)
  add_test(NAME mcu_golden COMMAND ${CMAKE_SOURCE_DIR}/tools/mcu/run_qemu.sh ${_mcu_images}/robotenis-golden.elf 120)
  # The budgets under -icount: writes build/mcu/budget.json.
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  add_test(NAME mcu_budget COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/tools/mcu/budget.py ${ROBOTENIS_MCU_BUILD_DIR})
  # The SLCAN link over UART1 to a host peer: receive interrupt and WFI.
  add_test(NAME mcu_slcan_link COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/tools/mcu/slcan_peer.py
           ${ROBOTENIS_MCU_BUILD_DIR}/slcan-link.sock ${_mcu_images}/robotenis-slcan-link.elf 60)
  # Processor in the loop: the firmware in QEMU, the plant on the host, against the host simulation.
  add_test(NAME mcu_pil COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/tools/mcu/pil_run.py
           ${CMAKE_BINARY_DIR} ${ROBOTENIS_MCU_BUILD_DIR} tabletennis)
  add_test(NAME mcu_pil_short COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/tools/mcu/pil_run.py
           ${CMAKE_BINARY_DIR} ${ROBOTENIS_MCU_BUILD_DIR} short)
  set_tests_properties(mcu_no_heap mcu_golden mcu_budget mcu_slcan_link mcu_pil mcu_pil_short PROPERTIES FIXTURES_REQUIRED mcu_images LABELS mcu TIMEOUT 400)
  # The static worst stack path of robotenis-fw's start-up and tick (-fstack-usage frames
  # on the ELF's call graph, the indirect calls from the script's table) against the
  # painted high-water marks mcu_budget measured: a bound below its measurement means the
  # analysis missed a frame or a call; each must also fit the stack the linker reserves.
  set_tests_properties(mcu_budget PROPERTIES FIXTURES_SETUP mcu_budget_run)
  add_test(NAME mcu_stack_usage COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/tools/mcu/stack_usage.py
           ${ROBOTENIS_MCU_BUILD_DIR} --check ${ROBOTENIS_MCU_BUILD_DIR}/budget.json)
  set_tests_properties(mcu_stack_usage PROPERTIES FIXTURES_REQUIRED "mcu_images;mcu_budget_run" LABELS mcu TIMEOUT 120)

  # The NUCLEO-H743ZI's images (built by mcu_build too): they cannot run here (QEMU 7.2 has no
  # STM32H7 machine), so they are checked as images: no heap, the vector table, the footprint.
  set(_nucleo_images ${ROBOTENIS_MCU_BUILD_DIR}/nucleo-h743zi)
  set(_nucleo_elfs ${_nucleo_images}/robotenis-fw.elf ${_nucleo_images}/robotenis-can.elf
                   ${_nucleo_images}/robotenis-golden.elf)
  add_test(NAME mcu_nucleo_no_heap COMMAND ${CMAKE_SOURCE_DIR}/tools/mcu/check_image.sh ${_nucleo_elfs})
  add_test(NAME mcu_nucleo_vectors COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/tools/mcu/check_vectors.py
           ${_nucleo_elfs})
  add_test(NAME mcu_nucleo_sizes COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/tools/mcu/image_sizes.py
           ${_nucleo_images}/sizes.json ${_nucleo_elfs})
  set_tests_properties(mcu_nucleo_no_heap mcu_nucleo_vectors mcu_nucleo_sizes PROPERTIES
                       FIXTURES_REQUIRED mcu_images LABELS mcu TIMEOUT 60)
endif()
