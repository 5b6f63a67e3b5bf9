gimballab_add_gtest(test_calibration
  SOURCES core/calibration/test_calibration_info.cpp core/calibration/test_ferraris.cpp core/calibration/test_auto_sections.cpp core/calibration/test_store_quality.cpp
  LINK gimballab_core_calibration gimballab_core_io)
