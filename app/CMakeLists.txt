# gimballab-cli: headless commands (core only; ui's report writer for `report`).
add_executable(gimballab-cli cli_main.cpp
  cli/cmd_protocols.cpp
  cli/cmd_simulate.cpp
  cli/cmd_demo.cpp
  cli/cmd_info.cpp
  cli/cmd_convert.cpp
  cli/cmd_calibrate.cpp
  cli/cmd_apply_cal.cpp
  cli/cmd_orient.cpp
  cli/cmd_broad.cpp
  cli/cmd_filters.cpp
  cli/cmd_tune.cpp
  cli/cmd_bench.cpp
  cli/cmd_evaluate.cpp
  cli/cmd_gimbal_cal.cpp
  cli/cmd_noise.cpp
  cli/cmd_align.cpp
  cli/cmd_session.cpp)
target_include_directories(gimballab-cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gimballab-cli PRIVATE gimballab_core CLI11::CLI11 gimballab_warnings)
if(GIMBALLAB_GUI)
  target_sources(gimballab-cli PRIVATE cli/cmd_report.cpp)
  target_link_libraries(gimballab-cli PRIVATE gimballab_report)
  target_compile_definitions(gimballab-cli PRIVATE GIMBALLAB_HAVE_REPORT=1)
  qt_add_executable(gimballab main.cpp)
  target_link_libraries(gimballab PRIVATE gimballab_ui gimballab_warnings)
endif()
