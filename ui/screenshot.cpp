#include "ui/screenshot.hpp"

#include <QApplication>
#include <QPixmap>
#include <QTimer>
#include <QWidget>
#include <cstdio>

namespace gimballab::ui {

void scheduleScreenshot(QWidget* w, const QString& path, int after_ms) {
  QTimer::singleShot(after_ms, w, [w, path] {
    w->repaint();
    const QPixmap pix = w->grab();
    if (pix.isNull() || !pix.save(path, "PNG")) {
      std::fprintf(stderr, "error: cannot write screenshot %s\n", qPrintable(path));
      QApplication::exit(1);
      return;
    }
    std::fprintf(stdout, "screenshot written to %s (%dx%d)\n", qPrintable(path), pix.width(), pix.height());
    QApplication::exit(0);
  });
}

}  // namespace gimballab::ui
