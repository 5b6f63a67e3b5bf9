# Google Benchmark targets: speed goals live here, never in unit tests.
find_package(benchmark REQUIRED)

# gimballab_add_bench(NAME SOURCES a.cpp ... LINK libs...)
function(gimballab_add_bench name)
  cmake_parse_arguments(B "" "" "SOURCES;LINK" ${ARGN})
  add_executable(${name} ${B_SOURCES})
  target_link_libraries(${name} PRIVATE ${B_LINK} benchmark::benchmark benchmark::benchmark_main gimballab_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)
endfunction()

# benchmarks (one line per topic)
gimballab_add_bench(bench_filters SOURCES bench_filters.cpp LINK gimballab_core_filters)
gimballab_add_bench(bench_session SOURCES bench_session.cpp LINK gimballab_core_session SQLite::SQLite3)
gimballab_add_bench(bench_parsers SOURCES bench_parsers.cpp LINK gimballab_core_io)
gimballab_add_bench(bench_evaluation SOURCES bench_evaluation.cpp LINK gimballab_core_evaluation)
gimballab_add_bench(bench_calibration SOURCES bench_calibration.cpp LINK gimballab_core_calibration)
gimballab_add_bench(bench_session_engine SOURCES bench_session_engine.cpp LINK gimballab_core_protocols)
gimballab_add_bench(bench_replay SOURCES bench_replay.cpp LINK gimballab_ui)
