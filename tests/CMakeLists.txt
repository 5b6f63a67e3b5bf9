# Test registration. Core tests are GoogleTest executables, one per module, each listing its
# sources in tests/core/<module>/tests.cmake. GUI tests (QtTest) run under Xvfb via ctest.
include(GoogleTest)

set(GIMBALLAB_TEST_ENV
  "GIMBALLAB_TEST_DATA=${GIMBALLAB_TEST_DATA_DIR}"
  "GIMBALLAB_RESOURCES=${GIMBALLAB_RESOURCES_DIR}")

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
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${GIMBALLAB_TEST_ENV}" LABELS core)
endfunction()

foreach(module layers math io session calibration filters gimbal protocols evaluation guided lessons)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/core/${module}/tests.cmake)
    include(core/${module}/tests.cmake)
  endif()
endforeach()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cli/tests.cmake)
  include(cli/tests.cmake)
endif()
if(GIMBALLAB_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
if(GIMBALLAB_FUZZ AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()
if(GIMBALLAB_GUI)
  foreach(part widgets ui)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/tests.cmake)
      include(${part}/tests.cmake)
    endif()
  endforeach()
endif()
