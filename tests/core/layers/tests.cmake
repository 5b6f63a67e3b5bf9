# core/ must never include a Qt header (docs/ARCHITECTURE.md, "Layers"): scanned at test time.
add_test(NAME core_has_no_qt
  COMMAND ${CMAKE_COMMAND} -DDIR=${PROJECT_SOURCE_DIR}/core -P ${CMAKE_CURRENT_SOURCE_DIR}/core/layers/check_no_qt.cmake)
set_tests_properties(core_has_no_qt PROPERTIES LABELS core)
