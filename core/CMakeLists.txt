# gimballab_core: the Qt-free library. Each module is its own static library
# (gimballab_core_<module>, sources listed in <module>/sources.cmake) so that its tests link
# only what they use; gimballab_core is the umbrella that links them all.
# In a fuzzing build the readers' own code carries libFuzzer's coverage instrumentation (the
# targets in tests/fuzz link libFuzzer itself); the tests and the CLI of that build do not.
if(GIMBALLAB_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
# Extra compile options of the core library alone (the `asan` preset keeps core at -O1, where
# the tests spend their time, and builds the code that only drives it at -O0).
set(GIMBALLAB_CORE_COMPILE_OPTIONS "" CACHE STRING "Extra compile options of the core library")
add_compile_options(${GIMBALLAB_CORE_COMPILE_OPTIONS})
set(GIMBALLAB_CORE_MODULES math io session calibration filters gimbal protocols evaluation guided lessons)

add_library(gimballab_core_base STATIC recording.cpp sample_timing.cpp result_table.cpp resource_paths.cpp atomic_file.cpp)
target_include_directories(gimballab_core_base PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(gimballab_core_base
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE gimballab_warnings)
target_compile_definitions(gimballab_core_base PUBLIC GIMBALLAB_VERSION="${PROJECT_VERSION}")
# The data search path (resource_paths.hpp) falls back to the source tree only for a program
# run from this build folder; no other file sees these folders.
set_source_files_properties(resource_paths.cpp PROPERTIES COMPILE_DEFINITIONS
  "GIMBALLAB_BUILD_DIR=\"${PROJECT_BINARY_DIR}\";GIMBALLAB_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")
set_target_properties(gimballab_core_base PROPERTIES POSITION_INDEPENDENT_CODE ON)

# gimballab_core_module(NAME SOURCES a.cpp ... [DEPS other_module ...] [LIBS target ...])
function(gimballab_core_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPS;LIBS" ${ARGN})
  set(target gimballab_core_${name})
  add_library(${target} STATIC ${M_SOURCES})
  target_link_libraries(${target} PUBLIC gimballab_core_base PRIVATE gimballab_warnings ${M_LIBS})
  foreach(dep ${M_DEPS})
    target_link_libraries(${target} PUBLIC gimballab_core_${dep})
  endforeach()
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

add_library(gimballab_core INTERFACE)
target_link_libraries(gimballab_core INTERFACE gimballab_core_base)
foreach(module ${GIMBALLAB_CORE_MODULES})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/sources.cmake)
    include(${module}/sources.cmake)
    target_link_libraries(gimballab_core INTERFACE gimballab_core_${module})
  endif()
endforeach()
