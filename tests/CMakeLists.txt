# Test registration. Core tests are GoogleTest executables, one per module, each listing its
# sources in tests/core/<module>/tests.cmake. GUI tests (QtTest) run under Xvfb via ctest.
include(GoogleTest)

set(GIMBALLAB_TEST_ENV
  "GIMBALLAB_TEST_DATA=${GIMBALLAB_TEST_DATA_DIR}"
  "GIMBALLAB_RESOURCES=${GIMBALLAB_RESOURCES_DIR}")

# The Qt-free tests (core modules and the CLI). ./test.sh runs them in the sanitized `asan`
# build and configures its `ci` build without them, so that each is built once.
option(GIMBALLAB_QT_FREE_TESTS "Build the core and CLI tests" ON)
# Compile options for the test programs' own sources only, never for the code under test
# (the `asan` preset builds them with -O0, which halves their compile time there).
set(GIMBALLAB_TEST_COMPILE_OPTIONS "" CACHE STRING "Extra compile options of the test programs' sources")

# gimballab_add_gtest(NAME SOURCES a.cpp ... LINK gimballab_core_<module> ...) or
# gimballab_add_gtest(NAME a.cpp ...) (links all of core): a GoogleTest executable, registered
# with ctest (one ctest entry per executable, which keeps ctest start-up cheap).
function(gimballab_add_gtest name)
  cmake_parse_arguments(T "" "" "SOURCES;LINK" ${ARGN})
  if(NOT T_SOURCES)
    set(T_SOURCES ${ARGN})
    set(T_LINK gimballab_core)
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LINK} GTest::gtest GTest::gtest_main gimballab_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/core)
  target_compile_options(${name} PRIVATE ${GIMBALLAB_TEST_COMPILE_OPTIONS})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${GIMBALLAB_TEST_ENV}" LABELS core)
endfunction()

if(GIMBALLAB_QT_FREE_TESTS)
  foreach(module layers math io session calibration filters gimbal protocols evaluation guided lessons timing)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/core/${module}/tests.cmake)
      include(core/${module}/tests.cmake)
    endif()
  endforeach()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cli/tests.cmake)
    include(cli/tests.cmake)
  endif()
endif()
if(GIMBALLAB_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
if(GIMBALLAB_FUZZ AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()
if(GIMBALLAB_GUI)
  include(cli/tests_gui.cmake)
  foreach(part widgets ui)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/tests.cmake)
      include(${part}/tests.cmake)
    endif()
  endforeach()
endif()
