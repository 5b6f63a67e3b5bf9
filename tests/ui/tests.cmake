# ui tests (QtTest, offscreen platform). gimballab_add_qtest comes from tests/widgets/tests.cmake,
# which is included first.
# The live source (StreamSource over the core streams) needs only QtCore and the core guided
# module, so its test compiles ui/device_source.cpp, ui/stream_source.cpp and ui/log_file.cpp itself instead of
# linking the whole gimballab_ui (which pulls in the VTK widgets).
gimballab_add_qtest(test_device_sources
  SOURCES ui/test_device_sources.cpp
    ${PROJECT_SOURCE_DIR}/ui/device_source.cpp ${PROJECT_SOURCE_DIR}/ui/device_source.hpp
    ${PROJECT_SOURCE_DIR}/ui/stream_source.cpp ${PROJECT_SOURCE_DIR}/ui/stream_source.hpp
    ${PROJECT_SOURCE_DIR}/ui/log_file.cpp ${PROJECT_SOURCE_DIR}/ui/log_file.hpp
  LINK gimballab_core_guided Qt6::Core)
target_include_directories(test_device_sources PRIVATE ${PROJECT_SOURCE_DIR})

# The app itself, killed in the middle of a session and started again with --resume.
if(TARGET gimballab)
  gimballab_add_qtest(test_app_kill_resume SOURCES ui/test_app_kill_resume.cpp
                      LINK gimballab_core_session gimballab_core_gimbal Qt6::Core GL)
  target_compile_definitions(test_app_kill_resume PRIVATE GIMBALLAB_APP="$<TARGET_FILE:gimballab>")
  add_dependencies(test_app_kill_resume gimballab)
endif()

# The GUI's recording loader service (worker thread, units question, cancel).
gimballab_add_qtest(test_loader_service SOURCES ui/test_loader_service.cpp LINK gimballab_ui)

# The report writer (QtGui only): collected results, CSV tables and the PDF.
gimballab_add_qtest(test_report_writer SOURCES ui/test_report_writer.cpp LINK gimballab_report)

# Teach mode: every lesson's slides and experiments, presenter mode, one loop of the kiosk demo.
gimballab_add_qtest(test_lesson_player SOURCES ui/test_lesson_player.cpp LINK gimballab_ui gimballab_core_lessons GL)
# The export menus of every plot (PNG / SVG / PDF) and table (copy, CSV).
gimballab_add_qtest(test_report_export SOURCES ui/test_report_export.cpp LINK gimballab_report)

# The Noise page (Allan deviation of a simulated static hold) and the bootstrap intervals on the
# evaluation page.
gimballab_add_qtest(test_noise_ci_pages SOURCES ui/test_noise_ci_pages.cpp LINK gimballab_ui)

# The Gimbal page: a simulated gimbal-identify session estimated, its table and GIMBAL.json.
gimballab_add_qtest(test_gimbal_model_page SOURCES ui/test_gimbal_model_page.cpp LINK gimballab_ui GL)

# The replay and inspection workspace (plots, cursor, 3D ghosts, export, keys).
gimballab_add_qtest(test_replay_workspace SOURCES ui/test_replay_workspace.cpp LINK gimballab_ui GL)

# Everyday habits: remembered state, recent files, the log file, themes, the manual, the menus.
gimballab_add_qtest(test_app_habits SOURCES ui/test_app_habits.cpp LINK gimballab_ui GL)

# Live devices in the GUI: the wizard's rate line on the device clock, the serial port list.
gimballab_add_qtest(test_live_devices_ui SOURCES ui/test_live_devices_ui.cpp LINK gimballab_ui GL)
# The device vanishing and coming back in the wizard: the status line while a serial port is
# gone and reopened, the gap stored, the session finished.
gimballab_add_qtest(test_wizard_device_loss SOURCES ui/test_wizard_device_loss.cpp LINK gimballab_ui GL)
# The live monitor page (any source, statistics, VQF view, recording with markers).
gimballab_add_qtest(test_live_monitor SOURCES ui/test_live_monitor.cpp LINK gimballab_ui)
# Light and dark theme: the texts, plots and 3D views of the gimbal, recording, evaluation and
# guided session pages read well (contrast), with screenshots of each.
gimballab_add_qtest(test_theme_pages SOURCES ui/test_theme_pages.cpp LINK gimballab_ui GL)
gimballab_add_qtest(test_start_page SOURCES ui/test_start_page.cpp LINK gimballab_ui GL)
