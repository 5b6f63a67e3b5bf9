gimballab_core_module(calibration
  SOURCES calibration/calibration_info.cpp calibration/ferraris_sections.cpp calibration/ferraris_calibration.cpp
          calibration/calibration_quality.cpp calibration/auto_sections.cpp calibration/calibration_store.cpp
          calibration/calibration_grades.cpp calibration/section_source.cpp
          calibration/calibration_report.cpp calibration/calibrate_recording.cpp
  DEPS math io)
