cmake_minimum_required(VERSION 3.20)
project(robotenis LANGUAGES CXX VERSION 0.1.0)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(ROBOTENIS_WERROR "Treat warnings as errors" OFF)
option(ROBOTENIS_SANITIZE "Build with AddressSanitizer and UBSan (host only)" OFF)
option(ROBOTENIS_TSAN "Build with ThreadSanitizer (host only; make tsan)" OFF)
option(ROBOTENIS_BUILD_TESTS "Build the CppUTest suites" ON)
option(ROBOTENIS_FUZZ "Build the libFuzzer harnesses (clang; tests/fuzz.cmake)" OFF)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
# toml++ in its header-only form: one fewer shared library, and the same
# headers serve a cross build for the board.
find_path(TOMLPLUSPLUS_INCLUDE_DIR toml++/toml.h REQUIRED)
add_library(robotenis_tomlplusplus INTERFACE)
target_include_directories(robotenis_tomlplusplus SYSTEM INTERFACE ${TOMLPLUSPLUS_INCLUDE_DIR})
target_compile_definitions(robotenis_tomlplusplus INTERFACE TOML_HEADER_ONLY=1)
find_package(CLI11 REQUIRED)
# JSON output of the programs (tools/ only; the firmware stays free of it).
find_package(nlohmann_json 3 REQUIRED)
# MuJoCo, the independent multibody reference (host_sim/mujoco; Debian's
# libmujoco-dev, whose CMake package needs libqhull-dev). Optional: without it
# `robotenis verify --mujoco` says so and exits 2.
find_package(mujoco QUIET)
option(ROBOTENIS_MUJOCO "Build the MuJoCo reference (host_sim/mujoco) and its commands" ${mujoco_FOUND})
if(ROBOTENIS_MUJOCO AND NOT mujoco_FOUND)
  message(FATAL_ERROR "ROBOTENIS_MUJOCO is on but MuJoCo was not found (apt-get install libmujoco-dev libqhull-dev)")
endif()

# The strict warning set every target of the project builds with.
add_library(robotenis_warnings INTERFACE)
target_compile_options(robotenis_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wconversion -Wsign-conversion -Wshadow -Wdouble-promotion
  -Wnon-virtual-dtor -Wold-style-cast -Wnull-dereference)
if(ROBOTENIS_WERROR)
  target_compile_options(robotenis_warnings INTERFACE -Werror)
endif()
if(ROBOTENIS_SANITIZE)
  # UBSan's vptr check needs RTTI, which firmware/ and drivers/ compile without.
  # A UBSan finding aborts its test: recovering, it would only print, and ctest keeps no
  # output of a test that passes.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize=vptr -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  # Keep assertions in this build: EIGEN_NO_MALLOC then really aborts on any
  # heap use by Eigen, and Eigen's own range checks run.
  add_compile_options(-UNDEBUG)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    # CppUTest's own leak detector replaces operator new, which clang's ASan runtime also
    # defines; CppUTest turns it off there and warns. LeakSanitizer reports the leaks instead.
    add_compile_definitions(CPPUTEST_MEM_LEAK_DETECTION_DISABLED)
  endif()
endif()
if(ROBOTENIS_FUZZ)
  # Coverage feedback for libFuzzer in every library the harnesses reach.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(ROBOTENIS_TSAN)
  if(ROBOTENIS_SANITIZE)
    message(FATAL_ERROR "ROBOTENIS_TSAN and ROBOTENIS_SANITIZE exclude each other (one sanitizer runtime a build)")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer -UNDEBUG)
  add_link_options(-fsanitize=thread)
endif()

# The layers, each including only from the ones before it (tools/check_layers.sh):
# firmware <- drivers <- host_sim, platform, config <- tools.
add_subdirectory(firmware)
add_subdirectory(firmware/system)
add_subdirectory(drivers)
add_subdirectory(host_sim)
add_subdirectory(platform)
add_subdirectory(config)
add_subdirectory(tools)

if(ROBOTENIS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
