# Cross-compiling the firmware for a 64-bit Arm Linux board (make target).
# Debian's g++-aarch64-linux-gnu; the header-only libraries (Eigen, CLI11,
# toml++) are taken from the build machine, since headers do not depend on
# the architecture.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
# By default one self-contained binary for the board: no shared libraries to
# match there (make target). The Debian package (make package) links against
# the board's own libc and libstdc++ instead: -DROBOTENIS_TARGET_STATIC=OFF.
if(NOT DEFINED ROBOTENIS_TARGET_STATIC OR ROBOTENIS_TARGET_STATIC)
  set(CMAKE_EXE_LINKER_FLAGS_INIT "-static")
endif()
