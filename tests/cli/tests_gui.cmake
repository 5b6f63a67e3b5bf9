# End-to-end tests that need the Qt part of the build: the GUI binary without a display and the
# PDF report of gimballab_report (the Qt-free CLI tests are in tests.cmake).
# The GUI binary started without a display (help, version and the no-display message).
if(TARGET gimballab)
  gimballab_add_gtest(test_gui_headless SOURCES cli/test_gui_headless.cpp LINK gimballab_core_base)
  add_dependencies(test_gui_headless gimballab)
  set_property(TEST test_gui_headless APPEND PROPERTY ENVIRONMENT "GIMBALLAB_GUI_APP=$<TARGET_FILE:gimballab>")
  set_tests_properties(test_gui_headless PROPERTIES LABELS cli)
endif()

# The PDF report page by page (pdftoppm / pdftotext of poppler-utils): a demo day and a guided
# session, no blank or overflowing page, the "k / N" footers, every table number in the text.
if(TARGET gimballab_report)
  gimballab_add_gtest(test_report_pages SOURCES cli/test_report_pages.cpp LINK gimballab_report)
  target_include_directories(test_report_pages PRIVATE ${PROJECT_SOURCE_DIR})
  add_dependencies(test_report_pages gimballab-cli)
  set_property(TEST test_report_pages APPEND PROPERTY ENVIRONMENT "GIMBALLAB_CLI=$<TARGET_FILE:gimballab-cli>")
  set_tests_properties(test_report_pages PROPERTIES LABELS cli TIMEOUT 300)
  # The bootstrap intervals and the paired comparison of `evaluate --ci` in the report's PDF.
  gimballab_add_gtest(test_report_ci SOURCES cli/test_report_ci.cpp LINK gimballab_report)
  target_include_directories(test_report_ci PRIVATE ${PROJECT_SOURCE_DIR})
  add_dependencies(test_report_ci gimballab-cli)
  set_property(TEST test_report_ci APPEND PROPERTY ENVIRONMENT "GIMBALLAB_CLI=$<TARGET_FILE:gimballab-cli>")
  set_tests_properties(test_report_ci PROPERTIES LABELS cli)
endif()
