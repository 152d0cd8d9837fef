# Every suite is a CppUTest binary registered with CTest.
# Debian 12's CppUTest CMake package file is broken: find it with pkg-config.
pkg_check_modules(CPPUTEST REQUIRED IMPORTED_TARGET cpputest)

add_library(robotenis_test_main STATIC support/cpputest_main.cpp)
target_link_libraries(robotenis_test_main PUBLIC PkgConfig::CPPUTEST)

# robotenis_add_test(NAME SOURCES a.cpp b.cpp LIBS lib1 lib2 [LABELS l] [TIMEOUT s])
function(robotenis_add_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE robotenis_test_main ${T_LIBS})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  add_test(NAME ${name} COMMAND ${name} -c)
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT ${T_TIMEOUT} LABELS "${T_LABELS}")
endfunction()

# The allocation counter: replaces the global operator new / delete in the
# binaries that link it. An OBJECT library, so that its definitions are linked
# as objects ahead of libCppUTest, whose MemoryLeakWarningPlugin defines the
# same operators; --allow-multiple-definition lets the first (ours) win.
# Any suite can link it: robotenis_add_test(... LIBS robotenis_alloc_counter).
add_library(robotenis_alloc_counter OBJECT support/alloc_counter.cpp)
target_include_directories(robotenis_alloc_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(robotenis_alloc_counter PRIVATE robotenis_warnings)
target_link_options(robotenis_alloc_counter INTERFACE LINKER:--allow-multiple-definition)
# Leak detection is inert where the counter owns operator new; turning off
# CppUTest's `new` macro also lets test files use placement and nothrow new.
target_compile_definitions(robotenis_alloc_counter INTERFACE CPPUTEST_MEM_LEAK_DETECTION_DISABLED)

# Each area keeps its suites in its own fragment, so their owners do not collide.
file(GLOB _fragments CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
list(SORT _fragments)
foreach(_f ${_fragments})
  include(${_f})
endforeach()
