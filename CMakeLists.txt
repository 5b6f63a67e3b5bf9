cmake_minimum_required(VERSION 3.25)
project(GimbalLab VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 23)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(GIMBALLAB_GUI "Build the Qt widgets, ui and the gimballab GUI" ON)
option(GIMBALLAB_WERROR "Treat warnings as errors" OFF)
option(GIMBALLAB_BENCH "Build the Google Benchmark targets" ON)
option(GIMBALLAB_FUZZ "Build libFuzzer targets (needs clang)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

# Project-wide warning set (docs/STYLE.md, rule 8), applied per target through this interface
# library.
add_library(gimballab_warnings INTERFACE)
target_compile_options(gimballab_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(GIMBALLAB_WERROR)
  target_compile_options(gimballab_warnings INTERFACE -Werror)
endif()

enable_testing()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(CLI11 REQUIRED)
find_package(GTest REQUIRED)
find_package(Threads REQUIRED)

set(GIMBALLAB_RESOURCES_DIR ${CMAKE_CURRENT_SOURCE_DIR}/resources)
# The recordings the tests read: part of the repository (tests/data/README.md).
set(GIMBALLAB_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/tests/data)

add_subdirectory(core)
if(GIMBALLAB_GUI)
  find_package(Qt6 6.4 REQUIRED COMPONENTS Core Gui Widgets OpenGLWidgets PrintSupport Svg SerialPort Network Test)
  find_package(QCustomPlotQt6 REQUIRED)
  find_package(Qt6 6.4 QUIET COMPONENTS Bluetooth)  # optional: NilsPod over Bluetooth LE
  find_package(MPI COMPONENTS C)
  find_package(VTK REQUIRED COMPONENTS CommonCore CommonDataModel CommonTransforms RenderingCore
    RenderingOpenGL2 InteractionStyle RenderingAnnotation RenderingFreeType FiltersSources FiltersCore
    FiltersGeneral CommonComputationalGeometry)
  qt_standard_project_setup()
  add_subdirectory(widgets)
  add_subdirectory(ui)
endif()
add_subdirectory(app)
add_subdirectory(tests)
# Install rules and the Debian package (resources/packaging/CMakeLists.txt). Installing and
# packaging take what is built (target gimballab_install_files) instead of building all tests.
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY ON)
add_subdirectory(resources/packaging)
