# QEMU's mps2-an500 (MPS2 + AN500: Cortex-M7, double-precision FPU, 25 MHz).
set(BOARD_DIR ${CMAKE_BINARY_DIR}/${ROBOTENIS_BOARD})
set(BOARD_LINKER_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an500.ld)

add_library(robotenis_mcu_board OBJECT board.cpp ${ROBOTENIS_MCU_RUNTIME_SOURCES})
target_include_directories(robotenis_mcu_board PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../..)
target_link_libraries(robotenis_mcu_board PUBLIC robotenis_mcu_firmware PRIVATE robotenis_mcu_warnings)

# robotenis_mcu_image(NAME SOURCES ... LIBS ...): an ELF image for this board
# in build/mcu/<board>/NAME.elf, with its link map and its sizes.
function(robotenis_mcu_image name)
  cmake_parse_arguments(I "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${I_SOURCES})
  target_link_libraries(${name} PRIVATE ${I_LIBS} robotenis_mcu_board robotenis_mcu_warnings)
  set_target_properties(${name} PROPERTIES OUTPUT_NAME ${name} SUFFIX .elf RUNTIME_OUTPUT_DIRECTORY ${BOARD_DIR}
                                           LINK_DEPENDS ${BOARD_LINKER_SCRIPT})
  target_link_options(${name} PRIVATE -T${BOARD_LINKER_SCRIPT} -Wl,--defsym=STACK_SIZE=${ROBOTENIS_MCU_STACK_SIZE}
                      -Wl,-Map=${BOARD_DIR}/${name}.map -Wl,--cref)
  target_link_libraries(${name} PRIVATE m)
  add_custom_command(TARGET ${name} POST_BUILD
    COMMAND ${CMAKE_SIZE} -A ${BOARD_DIR}/${name}.elf > ${BOARD_DIR}/${name}.size
    VERBATIM)
endfunction()

if(ROBOTENIS_GOLDEN_SOURCE AND ROBOTENIS_MOTION_SOURCE)
  robotenis_mcu_image(robotenis-golden
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/../../apps/golden_main.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/../../golden/golden_cases.cpp
            ${ROBOTENIS_GOLDEN_SOURCE} ${ROBOTENIS_MOTION_SOURCE}
    LIBS robotenis_mcu_firmware)
endif()

# The controller flying the table-tennis motion in the tick interrupt.
if(ROBOTENIS_MOTION_SOURCE)
  robotenis_mcu_image(robotenis-fw
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/../../apps/fw_main.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/../../apps/model_drives.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/../../golden/golden_cases.cpp
            ${ROBOTENIS_MOTION_SOURCE}
    LIBS robotenis_mcu_firmware)
endif()

# The SLCAN link over UART1 against a host peer (tools/mcu/slcan_peer.py).
robotenis_mcu_image(robotenis-slcan-link
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/../../apps/slcan_link_main.cpp ${CMAKE_CURRENT_SOURCE_DIR}/slcan_uart_bus.cpp
  LIBS robotenis_mcu_slcan robotenis_mcu_canopen robotenis_mcu_firmware)

# The processor-in-the-loop images: controller and master here, the plant on
# the host; the table-tennis motion, and the VM test's short motion.
foreach(_pil robotenis-pil:ROBOTENIS_MOTION_SOURCE robotenis-pil-short:ROBOTENIS_SHORT_MOTION_SOURCE)
  string(REPLACE ":" ";" _pil ${_pil})
  list(GET _pil 0 _name)
  list(GET _pil 1 _motion)
  if(${_motion})
    robotenis_mcu_image(${_name}
      SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/../../apps/pil_main.cpp ${CMAKE_CURRENT_SOURCE_DIR}/slcan_uart_bus.cpp
              ${CMAKE_CURRENT_SOURCE_DIR}/../../golden/golden_cases.cpp ${${_motion}}
      LIBS robotenis_mcu_slcan robotenis_mcu_canopen robotenis_mcu_firmware)
  endif()
endforeach()
