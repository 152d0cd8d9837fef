# Cross-compiling the control core for a Cortex-M7 with a double-precision FPU
# (STM32H7 / i.MX RT class; QEMU's mps2-an500), bare metal: Debian's
# gcc-arm-none-eabi with newlib-nano and its libstdc++ (tools/mcu/install-deps.sh).
#
# The core needs no exceptions, no RTTI and no thread-safe statics (there are
# no threads: one main loop and interrupts), so the image carries none of their
# support code. Eigen is header-only and taken from the build machine.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR cortex-m7)

set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_OBJCOPY arm-none-eabi-objcopy CACHE FILEPATH "")
set(CMAKE_SIZE arm-none-eabi-size CACHE FILEPATH "")
# A bare-metal compiler cannot link a test program without a board's start-up
# code: let CMake check the compiler with a static library instead.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(ROBOTENIS_MCU_CPU_FLAGS "-mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb")
set(ROBOTENIS_MCU_CXX_FLAGS "-fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit")
set(ROBOTENIS_MCU_COMMON_FLAGS "-ffunction-sections -fdata-sections -fstack-usage")

set(CMAKE_C_FLAGS_INIT "${ROBOTENIS_MCU_CPU_FLAGS} ${ROBOTENIS_MCU_COMMON_FLAGS}")
set(CMAKE_CXX_FLAGS_INIT "${ROBOTENIS_MCU_CPU_FLAGS} ${ROBOTENIS_MCU_COMMON_FLAGS} ${ROBOTENIS_MCU_CXX_FLAGS}")
set(CMAKE_ASM_FLAGS_INIT "${ROBOTENIS_MCU_CPU_FLAGS}")
# newlib-nano; the board supplies the start-up code (no crt0) and the linker script.
set(CMAKE_EXE_LINKER_FLAGS_INIT
    "${ROBOTENIS_MCU_CPU_FLAGS} --specs=nano.specs -nostartfiles -Wl,--gc-sections")

set(CMAKE_FIND_ROOT_PATH /usr/lib/arm-none-eabi)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
