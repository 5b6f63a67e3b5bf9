#include "ui/screenshot.hpp"

#include <QApplication>
#include <QPixmap>
#include <QTimer>
#include <QWidget>
#include <cstdio>

#include "core/atomic_file.hpp"

namespace gimballab::ui {

void scheduleScreenshot(QWidget* w, const QString& path, int after_ms) {
  QTimer::singleShot(after_ms, w, [w, path] {
    w->repaint();
    const QPixmap pix = w->grab();
    const auto saved = core::writeFileAtomicVia(path.toStdString(), [&](const std::string& temp) -> core::Result<void> {
      if (pix.isNull() || !pix.save(QString::fromStdString(temp), "PNG"))
        return core::fail(core::ErrorKind::Io, path.toStdString() + ": the image was not written");
      return {};
    });
    if (!saved) {
      std::fprintf(stderr, "error: cannot write screenshot %s: %s\n", qPrintable(path), saved.error().message.c_str());
      QApplication::exit(1);
      return;
    }
    std::fprintf(stdout, "screenshot written to %s (%dx%d)\n", qPrintable(path), pix.width(), pix.height());
    QApplication::exit(0);
  });
}

}  // namespace gimballab::ui
