// gimballab: the desktop lab assistant.
#include <QApplication>
#include <QCommandLineParser>
#include <cstdio>

#include "core/io/recording_loader.hpp"
#include "core/session/session_reader.hpp"
#include "ui/interactive_gimbal_page.hpp"
#include "ui/main_window.hpp"
#include "ui/screenshot.hpp"
#include "widgets/vtk_gl_widget.hpp"

int main(int argc, char** argv) {
  gimballab::widgets::VtkGlWidget::setDefaultSurfaceFormat();
  QApplication app(argc, argv);
  gimballab::core::io::setSessionRecordingLoader(gimballab::core::session::loadSessionRecording);
  QApplication::setApplicationName(QStringLiteral("GimbalLab"));
  QApplication::setOrganizationName(QStringLiteral("GimbalLab"));
  QApplication::setApplicationVersion(QStringLiteral(GIMBALLAB_VERSION));

  QCommandLineParser parser;
  parser.setApplicationDescription(QStringLiteral("Lab assistant for IMU sessions on a 3-axis gimbal"));
  parser.addHelpOption();
  parser.addVersionOption();
  parser.addPositionalArgument(QStringLiteral("file"), QStringLiteral("Recording or session to open"), QStringLiteral("[FILE]"));
  QCommandLineOption mode(QStringLiteral("mode"), QStringLiteral("guided, replay or teach"), QStringLiteral("mode"), QStringLiteral("teach"));
  QCommandLineOption protocol(QStringLiteral("protocol"), QStringLiteral("Protocol for guided mode"), QStringLiteral("name"));
  QCommandLineOption source(QStringLiteral("source"), QStringLiteral("simulator, serial:PORT, udp:PORT or internal (the sensor records to its own memory)"), QStringLiteral("source"), QStringLiteral("simulator"));
  QCommandLineOption shot(QStringLiteral("screenshot"), QStringLiteral("Render the window to a PNG after start-up and exit"), QStringLiteral("out.png"));
  QCommandLineOption after(QStringLiteral("after-ms"), QStringLiteral("Delay before the screenshot, ms"), QStringLiteral("ms"), QStringLiteral("1500"));
  QCommandLineOption dials(QStringLiteral("dials"), QStringLiteral("Start the interactive gimbal at BEARING,OUTER,INNER degrees"), QStringLiteral("b,o,i"));
  parser.addOptions({mode, protocol, source, shot, after, dials});
  parser.process(app);

  gimballab::ui::StartOptions opts;
  opts.mode = parser.value(mode);
  if (opts.mode != QLatin1String("guided") && opts.mode != QLatin1String("replay") && opts.mode != QLatin1String("teach")) {
    std::fprintf(stderr, "error: --mode must be guided, replay or teach, not '%s'\n", qPrintable(opts.mode));
    return 2;
  }
  opts.protocol = parser.value(protocol);
  opts.source = parser.value(source);
  if (!parser.positionalArguments().isEmpty()) opts.file = parser.positionalArguments().first();
  opts.quiet_errors = parser.isSet(shot);

  gimballab::ui::MainWindow window(opts);
  if (parser.isSet(dials)) {
    const QStringList parts = parser.value(dials).split(QLatin1Char(','));
    bool ok = parts.size() == 3;
    double v[3] = {0, 0, 0};
    for (int i = 0; ok && i < 3; ++i) v[i] = parts[i].toDouble(&ok);
    if (!ok) {
      std::fprintf(stderr, "error: --dials expects three numbers BEARING,OUTER,INNER in degrees\n");
      return 2;
    }
    window.gimbalPage()->setDials({v[0], v[1], v[2]}, false);
  }
  window.show();
  if (parser.isSet(shot)) {
    bool ok = false;
    const int ms = parser.value(after).toInt(&ok);
    if (!ok || ms < 0) {
      std::fprintf(stderr, "error: --after-ms must be a non-negative integer\n");
      return 2;
    }
    gimballab::ui::scheduleScreenshot(&window, parser.value(shot), ms);
  }
  return app.exec();
}
