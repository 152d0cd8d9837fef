# The MCU images: the control core (firmware/, drivers/canopen/, unchanged)
# cross-built for a Cortex-M7 with a double-precision FPU, with a board
# support per board. A project of its own, configured by tools/mcu/build.sh:
#
#   cmake -S platform/mcu -B build/mcu -DCMAKE_TOOLCHAIN_FILE=cmake/toolchain-arm-none-eabi.cmake \
#         -DROBOTENIS_GOLDEN_SOURCE=build/mcu/generated/golden_data.cpp \
#         -DROBOTENIS_MOTION_SOURCE=build/mcu/generated/motion_data.cpp
#
# Boards: mps2-an500 (QEMU; the default) and nucleo-h743zi (-DROBOTENIS_BOARD=nucleo-h743zi).
# Images: build/mcu/<board>/robotenis-fw.elf (the controller flying the
# table-tennis motion in the tick interrupt, with its budgets) and
# build/mcu/<board>/robotenis-golden.elf (the golden vectors).
cmake_minimum_required(VERSION 3.20)
project(robotenis_mcu LANGUAGES C CXX ASM)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
# -O2 rather than the host's -O3: the same speed on an in-order core, less flash.
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")
set(CMAKE_C_FLAGS_RELEASE "-O2 -DNDEBUG")

option(ROBOTENIS_WERROR "Treat warnings as errors" OFF)
set(ROBOTENIS_BOARD "mps2-an500" CACHE STRING "The board to build for: mps2-an500 (QEMU) or nucleo-h743zi")
set_property(CACHE ROBOTENIS_BOARD PROPERTY STRINGS mps2-an500 nucleo-h743zi)
if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/board/${ROBOTENIS_BOARD}/CMakeLists.txt)
  message(FATAL_ERROR "ROBOTENIS_BOARD=${ROBOTENIS_BOARD}: no such board under platform/mcu/board/")
endif()
# Where a board's images go; tools/mcu/build.sh builds each board in a tree of its
# own and puts every board's images beside each other, build/mcu/<board>/.
set(ROBOTENIS_IMAGE_DIR ${CMAKE_BINARY_DIR}/${ROBOTENIS_BOARD} CACHE PATH "Where the board's images are written")
set(ROBOTENIS_GOLDEN_SOURCE "" CACHE FILEPATH "golden_data.cpp written by the host's make_golden")
set(ROBOTENIS_MOTION_SOURCE "" CACHE FILEPATH "motion_data.cpp written by the host's make_golden")
set(ROBOTENIS_SHORT_MOTION_SOURCE "" CACHE FILEPATH "motion_short.cpp written by the host's make_golden")
set(ROBOTENIS_MCU_STACK_SIZE 10240 CACHE STRING "[bytes] main stack of the images: the tick's static worst path (a target planned in the interrupt) is 8.4 KB")

get_filename_component(ROBOTENIS_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)

find_package(Eigen3 3.3 NO_MODULE QUIET)
if(NOT TARGET Eigen3::Eigen)
  find_path(EIGEN3_INCLUDE_DIR Eigen/Core PATHS /usr/include/eigen3 NO_CMAKE_FIND_ROOT_PATH REQUIRED)
  add_library(Eigen3::Eigen INTERFACE IMPORTED)
  target_include_directories(Eigen3::Eigen INTERFACE ${EIGEN3_INCLUDE_DIR})
endif()

add_library(robotenis_mcu_warnings INTERFACE)
target_compile_options(robotenis_mcu_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wconversion -Wsign-conversion -Wshadow -Wdouble-promotion
  -Wnon-virtual-dtor -Wold-style-cast -Wnull-dereference)
if(ROBOTENIS_WERROR)
  target_compile_options(robotenis_mcu_warnings INTERFACE -Werror)
endif()

# The control core, every source of firmware/ as it is on the host (globbed,
# so a unit added there is built here too).
file(GLOB ROBOTENIS_FIRMWARE_SOURCES CONFIGURE_DEPENDS ${ROBOTENIS_ROOT}/firmware/*/*.cpp)
add_library(robotenis_mcu_firmware STATIC ${ROBOTENIS_FIRMWARE_SOURCES})
target_include_directories(robotenis_mcu_firmware PUBLIC ${ROBOTENIS_ROOT}/firmware)
target_link_libraries(robotenis_mcu_firmware PUBLIC Eigen3::Eigen PRIVATE robotenis_mcu_warnings)
# The images drain the telemetry ring every tick: 16 records are plenty, and
# the 256 of a Linux process would take 84 KB of the RAM.
target_compile_definitions(robotenis_mcu_firmware PUBLIC EIGEN_NO_MALLOC EIGEN_MPL2_ONLY ROBOTENIS_TELEMETRY_RECORDS=16)

# The CANopen master and the frame arithmetic: firmware too (no OS, no heap).
file(GLOB ROBOTENIS_CANOPEN_SOURCES CONFIGURE_DEPENDS ${ROBOTENIS_ROOT}/drivers/canopen/*.cpp)
add_library(robotenis_mcu_canopen STATIC ${ROBOTENIS_CANOPEN_SOURCES} ${ROBOTENIS_ROOT}/drivers/can/can_frame.cpp)
target_include_directories(robotenis_mcu_canopen PUBLIC ${ROBOTENIS_ROOT})
target_link_libraries(robotenis_mcu_canopen PUBLIC robotenis_mcu_firmware PRIVATE robotenis_mcu_warnings)

# The SLCAN codec of the serial CAN link (firmware rules; also built for the host's tests).
add_library(robotenis_mcu_slcan STATIC ${CMAKE_CURRENT_SOURCE_DIR}/can/slcan.cpp)
target_include_directories(robotenis_mcu_slcan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${ROBOTENIS_ROOT})
target_link_libraries(robotenis_mcu_slcan PUBLIC robotenis_mcu_firmware PRIVATE robotenis_mcu_warnings)

# The run time and the console, common to every board (linked into each
# image with the board's own support as objects: the vector table and the
# run time's replacements of library symbols must always be in).
set(ROBOTENIS_MCU_RUNTIME_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/common/runtime.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/common/console.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/common/semihosting.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/common/format.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/common/libc_format.cpp)

add_subdirectory(board/${ROBOTENIS_BOARD})
