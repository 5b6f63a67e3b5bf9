# libFuzzer targets for the file readers and the live-device decoders (GIMBALLAB_FUZZ=ON,
# clang only), built by the `asan` preset next to the sanitized tests and run by
# tests/fuzz/run_fuzz.sh. The readers' own code carries the coverage instrumentation
# (core/CMakeLists.txt).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "GIMBALLAB_FUZZ=ON needs clang (libFuzzer); fuzz targets are not built")
  return()
endif()

# gimballab_add_fuzzer(<name> <source> <core library>...)
function(gimballab_add_fuzzer name source)
  add_executable(${name} ${source})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address -g)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address)
  target_link_libraries(${name} PRIVATE ${ARGN})
endfunction()

gimballab_add_fuzzer(fuzz_nilspod fuzz_nilspod.cpp gimballab_core_io)
gimballab_add_fuzzer(fuzz_csv fuzz_csv.cpp gimballab_core_io)
gimballab_add_fuzzer(fuzz_session fuzz_session.cpp gimballab_core_session)
gimballab_add_fuzzer(fuzz_device_lines fuzz_device_lines.cpp gimballab_core_io)
gimballab_add_fuzzer(fuzz_device_profile fuzz_device_profile.cpp gimballab_core_io)
gimballab_add_fuzzer(fuzz_calibration fuzz_calibration.cpp gimballab_core_calibration)
gimballab_add_fuzzer(fuzz_protocol fuzz_protocol.cpp gimballab_core_protocols)
gimballab_add_fuzzer(fuzz_lessons fuzz_lessons.cpp gimballab_core_lessons)
gimballab_add_fuzzer(fuzz_sections fuzz_sections.cpp gimballab_core_calibration)
gimballab_add_fuzzer(fuzz_broad fuzz_broad.cpp gimballab_core_io hdf5::hdf5)
gimballab_add_fuzzer(fuzz_nilspod_ble fuzz_nilspod_ble.cpp gimballab_core_io)
