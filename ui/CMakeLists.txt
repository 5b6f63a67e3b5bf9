# gimballab_report: the PDF / CSV report writer, its layout and its QCustomPlot charts (the
# same charts as on screen). Qt Widgets and QCustomPlot but no VTK, so gimballab-cli can use it
# with the offscreen platform.
add_library(gimballab_report STATIC report_writer.cpp report_writer.hpp
  report_layout.cpp report_layout.hpp report_charts.cpp report_charts.hpp
  report_export.cpp report_export.hpp)
target_include_directories(gimballab_report PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gimballab_report PUBLIC gimballab_core Qt6::Widgets Qt6::Svg QCustomPlotQt6::QCustomPlotQt6
  PRIVATE gimballab_warnings)

# gimballab_ui: main window, pages and workflows. Depends on widgets and core.
add_library(gimballab_ui STATIC
  main_window.cpp main_window.hpp
  start_page.cpp start_page.hpp
  app_settings.cpp app_settings.hpp
  log_file.cpp log_file.hpp
  manual_dialog.cpp manual_dialog.hpp
  theme.cpp theme.hpp
  calibration_page.cpp calibration_page.hpp
  calibration_display.cpp calibration_display.hpp
  calibration_history_table.cpp calibration_history_table.hpp
  calibration_results_view.cpp calibration_results_view.hpp
  calibration_section_table.cpp calibration_section_table.hpp
  calibration_units_dialog.cpp calibration_units_dialog.hpp
  recording_loader_service.cpp recording_loader_service.hpp
  interactive_gimbal_page.cpp interactive_gimbal_page.hpp
  screenshot.cpp screenshot.hpp
  device_source.cpp device_source.hpp
  recording_page.cpp recording_page.hpp
  replay_workspace.cpp replay_workspace.hpp
  replay_filter_panel.cpp replay_filter_panel.hpp
  replay_tuning_panel.cpp replay_tuning_panel.hpp
  evaluation_page.cpp evaluation_page.hpp
  gimbal_model_page.cpp gimbal_model_page.hpp
  noise_page.cpp noise_page.hpp
  session_wizard.cpp session_wizard.hpp
  wizard_setup_page.cpp wizard_setup_page.hpp
  wizard_step_page.cpp wizard_step_page.hpp
  wizard_result_page.cpp wizard_result_page.hpp
  stream_source.cpp stream_source.hpp
  ble_transport_qt.cpp ble_transport_qt.hpp
  live_monitor_page.cpp live_monitor_page.hpp
  result_table_view.cpp result_table_view.hpp
  lesson_player.cpp lesson_player.hpp
  lesson_kiosk.cpp lesson_kiosk.hpp)
target_include_directories(gimballab_ui PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gimballab_ui
  PUBLIC gimballab_widgets gimballab_report Qt6::Widgets Qt6::PrintSupport Qt6::Svg Qt6::Network Qt6::SerialPort
  PRIVATE gimballab_warnings)
set_target_properties(gimballab_ui PROPERTIES AUTOMOC ON)
# NilsPod over Bluetooth LE needs Qt Bluetooth (qt6-connectivity-dev); built without it if missing.
if(TARGET Qt6::Bluetooth)
  target_link_libraries(gimballab_ui PRIVATE Qt6::Bluetooth)
  target_compile_definitions(gimballab_ui PRIVATE GIMBALLAB_HAVE_BLUETOOTH=1)
endif()
