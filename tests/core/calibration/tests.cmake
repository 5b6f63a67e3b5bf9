gimballab_add_gtest(test_calibration
  SOURCES core/calibration/test_calibration_info.cpp core/calibration/test_ferraris.cpp core/calibration/test_auto_sections.cpp core/calibration/test_store_quality.cpp core/calibration/test_simulated.cpp
  LINK gimballab_core_calibration gimballab_core_io gimballab_core_protocols)

# Atomic outputs: kills during a large write, read-only folders, a full disk, two processes
# saving to one calibration store.
gimballab_add_gtest(test_atomic_outputs
  SOURCES core/calibration/test_atomic_outputs.cpp
  LINK gimballab_core_calibration gimballab_core_io)

# End-to-end tests of the calibrate / apply-cal commands against the built gimballab-cli.
if(TARGET gimballab-cli)
  gimballab_add_gtest(test_calibration_cli
    SOURCES core/calibration/test_cli_calibrate.cpp
    LINK gimballab_core_calibration gimballab_core_io)
  target_compile_definitions(test_calibration_cli PRIVATE GIMBALLAB_CLI="$<TARGET_FILE:gimballab-cli>")
  add_dependencies(test_calibration_cli gimballab-cli)
endif()
