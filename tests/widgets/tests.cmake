# GUI tests (QtTest). Anything touching OpenGL runs under Xvfb: ctest calls them through
# xvfb-run when it exists (test.sh makes sure it does).
find_program(XVFB_RUN xvfb-run)

# gimballab_add_qtest(NAME SOURCES a.cpp ... LINK libs... [GL])
function(gimballab_add_qtest name)
  cmake_parse_arguments(T "GL" "" "SOURCES;LINK" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LINK} Qt6::Test gimballab_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)
  set_target_properties(${name} PROPERTIES AUTOMOC ON)
  if(T_GL AND XVFB_RUN)
    add_test(NAME ${name} COMMAND ${XVFB_RUN} -a -s "-screen 0 1280x1024x24" $<TARGET_FILE:${name}>)
    set_tests_properties(${name} PROPERTIES ENVIRONMENT "${GIMBALLAB_TEST_ENV}" LABELS gui)
  else()
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES ENVIRONMENT "${GIMBALLAB_TEST_ENV};QT_QPA_PLATFORM=offscreen" LABELS gui)
  endif()
endfunction()

gimballab_add_qtest(test_gimbal_view SOURCES widgets/test_gimbal_view.cpp LINK gimballab_ui GL)
gimballab_add_qtest(test_recording_page SOURCES ui/test_recording_page.cpp LINK gimballab_ui GL)
gimballab_add_qtest(test_calibration_page SOURCES ui/test_calibration_page.cpp LINK gimballab_ui GL)
gimballab_add_qtest(test_evaluation_page SOURCES ui/test_evaluation_page.cpp LINK gimballab_ui)
