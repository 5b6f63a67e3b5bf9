# Installation in the FHS places (GNUInstallDirs) and the Debian package (CPack DEB).
#
#   cmake --build build/release --target gimballab_install_files
#   cmake --install build/release --prefix /usr/local
#   cpack --config build/release/CPackConfig.cmake -B build/release/package
#
# Layout under the prefix:
#   bin/gimballab, bin/gimballab-cli
#   share/gimballab/{protocols,devices,lessons}      data (core/resource_paths.hpp finds it)
#   share/applications/org.gimballab.GimbalLab.desktop
#   share/metainfo/org.gimballab.GimbalLab.metainfo.xml
#   share/icons/hicolor/scalable/apps/gimballab.svg, .../<N>x<N>/apps/gimballab.png
#   share/man/man1/gimballab.1.gz, gimballab-cli.1.gz   (help2man from --help, at build time)
#   share/bash-completion/completions/gimballab-cli
#   share/doc/gimballab/   README, the docs (the manual the app shows on F1), copyright, changelog
include(GNUInstallDirs)

set(GIMBALLAB_APP_ID org.gimballab.GimbalLab)
set(GIMBALLAB_MAINTAINER "GimbalLab maintainers <maintainers@users.noreply.gimballab.example>"
    CACHE STRING "Maintainer named in the Debian package")
set(GIMBALLAB_DOCDIR ${CMAKE_INSTALL_DATAROOTDIR}/doc/gimballab)
set(GIMBALLAB_DATADIR ${CMAKE_INSTALL_DATAROOTDIR}/gimballab)
set(_pkg ${CMAKE_CURRENT_SOURCE_DIR})
set(_out ${CMAKE_CURRENT_BINARY_DIR})

# --- programs and data ------------------------------------------------------------------------
install(TARGETS gimballab-cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(TARGET gimballab)
  install(TARGETS gimballab RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
foreach(kind protocols devices lessons)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/resources/${kind} DESTINATION ${GIMBALLAB_DATADIR} OPTIONAL
          FILE_PERMISSIONS OWNER_READ OWNER_WRITE GROUP_READ WORLD_READ)
endforeach()

# --- documentation: the project's docs are also the app's manual (Help > Manual) --------------
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${GIMBALLAB_DOCDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${GIMBALLAB_DOCDIR} FILES_MATCHING PATTERN "*.md")
install(FILES ${PROJECT_SOURCE_DIR}/resources/screenshots/interactive-gimbal.png
        DESTINATION ${GIMBALLAB_DOCDIR}/resources/screenshots)
install(FILES ${_pkg}/copyright DESTINATION ${GIMBALLAB_DOCDIR})
# Debian wants the changelog compressed without a time stamp (gzip -n).
configure_file(${_pkg}/changelog.in ${_out}/changelog.txt @ONLY)
find_program(GZIP_PROGRAM gzip REQUIRED)
add_custom_command(OUTPUT ${_out}/changelog.gz
  COMMAND ${CMAKE_COMMAND} -E copy ${_out}/changelog.txt ${_out}/changelog
  COMMAND ${GZIP_PROGRAM} -9nf ${_out}/changelog
  DEPENDS ${_out}/changelog.txt VERBATIM)
set(_generated ${_out}/changelog.gz)
install(FILES ${_out}/changelog.gz DESTINATION ${GIMBALLAB_DOCDIR})

# --- shell completion -------------------------------------------------------------------------
install(FILES ${_pkg}/gimballab-cli.bash-completion DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/bash-completion/completions
        RENAME gimballab-cli)

# --- manual pages: help2man from each program's --help (no display needed) -------------------
find_program(HELP2MAN help2man)
if(HELP2MAN)
  set(_programs gimballab-cli)
  if(TARGET gimballab)
    list(APPEND _programs gimballab)
  endif()
  foreach(prog ${_programs})
    add_custom_command(OUTPUT ${_out}/${prog}.1.gz
      COMMAND ${CMAKE_COMMAND} -E env --unset=DISPLAY --unset=WAYLAND_DISPLAY
              ${HELP2MAN} --no-info --no-discard-stderr --version-string=${PROJECT_VERSION}
              --include=${_pkg}/${prog}.h2m --include=${_pkg}/data-paths.h2m
              --output=${_out}/${prog}.1 $<TARGET_FILE:${prog}>
      COMMAND ${GZIP_PROGRAM} -9nf ${_out}/${prog}.1
      DEPENDS ${prog} ${_pkg}/${prog}.h2m ${_pkg}/data-paths.h2m
      COMMENT "Manual page of ${prog} (help2man)" VERBATIM)
    list(APPEND _generated ${_out}/${prog}.1.gz)
    install(FILES ${_out}/${prog}.1.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
  endforeach()
else()
  message(WARNING "help2man not found: the manual pages are not built (install-deps.sh installs it)")
endif()

# --- desktop entry, icons, AppStream metainfo (GUI only) --------------------------------------
if(TARGET gimballab)
  install(FILES ${_pkg}/${GIMBALLAB_APP_ID}.desktop DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/applications)
  configure_file(${_pkg}/${GIMBALLAB_APP_ID}.metainfo.xml ${_out}/${GIMBALLAB_APP_ID}.metainfo.xml @ONLY)
  install(FILES ${_out}/${GIMBALLAB_APP_ID}.metainfo.xml DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/metainfo)
  set(_icons ${CMAKE_INSTALL_DATAROOTDIR}/icons/hicolor)
  install(FILES ${_pkg}/gimballab.svg DESTINATION ${_icons}/scalable/apps)
  find_program(RSVG_CONVERT rsvg-convert)
  if(RSVG_CONVERT)
    foreach(size 16 22 24 32 48 64 128 256)
      add_custom_command(OUTPUT ${_out}/icons/${size}/gimballab.png
        COMMAND ${CMAKE_COMMAND} -E make_directory ${_out}/icons/${size}
        COMMAND ${RSVG_CONVERT} -w ${size} -h ${size} ${_pkg}/gimballab.svg -o ${_out}/icons/${size}/gimballab.png
        DEPENDS ${_pkg}/gimballab.svg VERBATIM)
      list(APPEND _generated ${_out}/icons/${size}/gimballab.png)
      install(FILES ${_out}/icons/${size}/gimballab.png DESTINATION ${_icons}/${size}x${size}/apps)
    endforeach()
  else()
    message(WARNING "rsvg-convert not found: only the SVG icon is installed (install-deps.sh installs librsvg2-bin)")
  endif()
endif()

# Everything `cmake --install` and CPack take: the programs and the generated files. Install
# and package do not build the whole tree (CMAKE_SKIP_INSTALL_ALL_DEPENDENCY, top CMakeLists):
# build this target (or all) first.
add_custom_target(gimballab_install_files ALL DEPENDS ${_generated})
add_dependencies(gimballab_install_files gimballab-cli)
if(TARGET gimballab)
  add_dependencies(gimballab_install_files gimballab)
endif()

# --- Debian package ---------------------------------------------------------------------------
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME gimballab)
set(CPACK_PACKAGE_VENDOR "GimbalLab")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "${GIMBALLAB_MAINTAINER}")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "IMU calibration and orientation evaluation on a 3-axis gimbal")
set(CPACK_PACKAGE_DESCRIPTION
    "GimbalLab is a lab assistant for IMU sessions on a manual 3-axis gimbal.
It walks an operator through the Ferraris calibration and the
orientation-evaluation protocols step by step, records live data from serial
or UDP devices or imports NilsPod recordings, computes imucal-compatible
calibrations and the errors of orientation filters (gyro integration,
Madgwick, Mahony, a VQF-class filter), and exports result tables and PDF
reports.
.
The package holds the desktop application (gimballab) and the command line
(gimballab-cli), which runs every computation of the application for batch
work and scripts.")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_INSTALL_DEFAULT_DIRECTORY_PERMISSIONS
    OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# The libraries come from dpkg-shlibdeps; Qt's X11 platform plugin is loaded at run time, so
# its package is named here.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "qt6-qpa-plugins")
# poppler-utils: pdftoppm shows the report pages in the kiosk demo (--mode demo).
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "libgl1-mesa-dri, poppler-utils")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "xvfb")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
