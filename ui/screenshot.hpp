#pragma once
/// \file screenshot.hpp
/// `--screenshot OUT.png [--after-ms N]`: render a widget to a PNG after start-up, then quit.
#include <QString>

class QWidget;

namespace gimballab::ui {

/// After `after_ms`, grabs `w` (OpenGL children included) into `path` and quits the
/// application with exit code 0, or 1 (with a message on stderr) if the file cannot be written.
void scheduleScreenshot(QWidget* w, const QString& path, int after_ms);

}  // namespace gimballab::ui
