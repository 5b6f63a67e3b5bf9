# gimballab_widgets: reusable Qt widgets (3D gimbal view, dials, plots). Depends on core only.
add_library(gimballab_widgets STATIC
  vtk_gl_widget.cpp vtk_gl_widget.hpp
  gimbal_view_3d.cpp gimbal_view_3d.hpp
  dial_control.cpp dial_control.hpp
  time_series_plot.cpp time_series_plot.hpp
  section_band_editor.cpp section_band_editor.hpp)
target_include_directories(gimballab_widgets PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gimballab_widgets
  PUBLIC gimballab_core Qt6::Widgets Qt6::OpenGLWidgets QCustomPlotQt6::QCustomPlotQt6 ${VTK_LIBRARIES}
  PRIVATE gimballab_warnings)
set_target_properties(gimballab_widgets PROPERTIES AUTOMOC ON)
# VTK headers trip -Wshadow/-Wconversion; they are system headers here.
get_target_property(_vtk_inc VTK::CommonCore INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(gimballab_widgets SYSTEM PUBLIC ${_vtk_inc})
vtk_module_autoinit(TARGETS gimballab_widgets MODULES ${VTK_LIBRARIES})
