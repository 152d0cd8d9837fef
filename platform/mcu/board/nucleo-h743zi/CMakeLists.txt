# The NUCLEO-H743ZI (STM32H743ZI: Cortex-M7, double-precision FPU, 480 MHz).
# Its images are built and checked here; they run on the board only (QEMU
# 7.2 has no STM32H7 machine): tools/mcu/flash.sh, `make flash BOARD=nucleo-h743zi`.
set(BOARD_DIR ${ROBOTENIS_IMAGE_DIR})
set(BOARD_LINKER_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/nucleo_h743zi.ld)

add_library(robotenis_mcu_board OBJECT board.cpp ${ROBOTENIS_MCU_RUNTIME_SOURCES})
target_include_directories(robotenis_mcu_board PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../..)
target_link_libraries(robotenis_mcu_board PUBLIC robotenis_mcu_firmware PRIVATE robotenis_mcu_warnings)

# The FDCAN backend: the pure layout and the register side.
add_library(robotenis_mcu_fdcan STATIC ${CMAKE_CURRENT_SOURCE_DIR}/../../can/fdcan_layout.cpp
                                       ${CMAKE_CURRENT_SOURCE_DIR}/../../can/fdcan_bus.cpp)
target_include_directories(robotenis_mcu_fdcan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../.. ${ROBOTENIS_ROOT})
target_link_libraries(robotenis_mcu_fdcan PUBLIC robotenis_mcu_firmware PRIVATE robotenis_mcu_warnings)

# robotenis_mcu_image(NAME SOURCES ... LIBS ...): an ELF image for this board
# in build/mcu/<board>/NAME.elf, with its link map, its sizes and a raw binary.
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
    COMMAND ${CMAKE_OBJCOPY} -O binary ${BOARD_DIR}/${name}.elf ${BOARD_DIR}/${name}.bin
    VERBATIM)
endfunction()

if(ROBOTENIS_GOLDEN_SOURCE AND ROBOTENIS_MOTION_SOURCE)
  robotenis_mcu_image(robotenis-golden
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/../../apps/golden_main.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/../../golden/golden_cases.cpp
            ${ROBOTENIS_GOLDEN_SOURCE} ${ROBOTENIS_MOTION_SOURCE}
    LIBS robotenis_mcu_firmware)
endif()

if(ROBOTENIS_MOTION_SOURCE)
  # The controller against the in-image drives, its tick TIM6's interrupt:
  # the budget run of mps2-an500, here in real cycles.
  robotenis_mcu_image(robotenis-fw
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/../../apps/fw_main.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/../../apps/model_drives.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/../../golden/golden_cases.cpp
            ${ROBOTENIS_MOTION_SOURCE}
    LIBS robotenis_mcu_firmware)
  # The controller and the CiA 402 master, the drives on FDCAN1.
  robotenis_mcu_image(robotenis-can
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/can_main.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/../../golden/golden_cases.cpp
            ${ROBOTENIS_MOTION_SOURCE}
    LIBS robotenis_mcu_fdcan robotenis_mcu_canopen robotenis_mcu_firmware)
endif()
