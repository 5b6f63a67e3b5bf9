// gimballab: the desktop lab assistant.
#include <QApplication>
#include <QCommandLineParser>
#include <QTimer>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <tuple>

#include "core/guided/guided_setup.hpp"
#include "core/io/recording_loader.hpp"
#include "core/session/session_reader.hpp"
#include "ui/app_settings.hpp"
#include "ui/ble_transport_qt.hpp"
#include "ui/interactive_gimbal_page.hpp"
#include "ui/log_file.hpp"
#include "ui/lesson_kiosk.hpp"
#include "ui/main_window.hpp"
#include "ui/screenshot.hpp"
#include "ui/theme.hpp"
#include "widgets/vtk_gl_widget.hpp"

namespace {

/// The command line of the GUI: one definition for `--help` (answered before the GUI starts)
/// and for the run.
struct CommandLine {
  QCommandLineParser parser;
  QCommandLineOption mode{QStringLiteral("mode"), QStringLiteral("guided, replay, teach or demo (kiosk loop)"), QStringLiteral("mode"), QStringLiteral("teach")};
  QCommandLineOption protocol{QStringLiteral("protocol"), QStringLiteral("Protocol for guided mode"), QStringLiteral("name")};
  QCommandLineOption source{QStringLiteral("source"), QStringLiteral("simulator, simulator-manual, serial:PORT, udp:PORT, replay:FILE, ble:ADDRESS, internal or internal:ble:ADDRESS (the sensor records to its own memory; with an address the session starts and stops its logging over Bluetooth LE)"), QStringLiteral("source"), QStringLiteral("simulator")};
  QCommandLineOption deviceProfile{QStringLiteral("device-profile"), QStringLiteral("Device profile JSON (units, scale, rate) of a serial or UDP device"), QStringLiteral("file")};
  QCommandLineOption shot{QStringLiteral("screenshot"), QStringLiteral("Render the window to a PNG after start-up and exit"), QStringLiteral("out.png")};
  QCommandLineOption after{QStringLiteral("after-ms"), QStringLiteral("Delay before the screenshot, ms"), QStringLiteral("ms"), QStringLiteral("1500")};
  QCommandLineOption dials{QStringLiteral("dials"), QStringLiteral("Start the interactive gimbal at BEARING,OUTER,INNER degrees"), QStringLiteral("b,o,i")};
  QCommandLineOption start{QStringLiteral("start"), QStringLiteral("Guided mode: start the session right away")};
  QCommandLineOption resume{QStringLiteral("resume"), QStringLiteral("Guided mode: resume the newest interrupted session without asking")};
  QCommandLineOption quitDone{QStringLiteral("quit-when-done"), QStringLiteral("Guided mode: exit when the session ends (status 0 when its results were saved)")};
  QCommandLineOption speed{QStringLiteral("speed"), QStringLiteral("Simulated operator's speed factor (default 1)"), QStringLiteral("x")};
  QCommandLineOption reps{QStringLiteral("repetitions"), QStringLiteral("Repetitions of the protocol"), QStringLiteral("n")};
  QCommandLineOption sensor{QStringLiteral("sensor"), QStringLiteral("Sensor id of the session"), QStringLiteral("id")};
  QCommandLineOption sessionDir{QStringLiteral("session-dir"), QStringLiteral("Folder of the session files"), QStringLiteral("dir")};
  QCommandLineOption store{QStringLiteral("store"), QStringLiteral("Calibration store folder"), QStringLiteral("dir")};
  QCommandLineOption simImu{QStringLiteral("sim-imu"), QStringLiteral("Simulated sensor's errors: none (default), typical or a JSON file"), QStringLiteral("errors")};
  QCommandLineOption simGimbal{QStringLiteral("sim-gimbal"), QStringLiteral("Simulated gimbal's construction errors: none (default), typical or a JSON file"), QStringLiteral("errors")};
  QCommandLineOption seed{QStringLiteral("seed"), QStringLiteral("Seed of the simulated errors and noise"), QStringLiteral("n"), QStringLiteral("1")};
  QCommandLineOption theme{QStringLiteral("theme"), QStringLiteral("Colours: system (the desktop's), light or dark (default: the last chosen in View > Theme)"), QStringLiteral("theme")};

  CommandLine() {
    parser.setApplicationDescription(QStringLiteral("Lab assistant for IMU sessions on a 3-axis gimbal"));
    parser.addHelpOption();
    parser.addVersionOption();
    parser.addPositionalArgument(QStringLiteral("file"), QStringLiteral("Recording or session to open"), QStringLiteral("[FILE]"));
    parser.addOptions({mode, protocol, source, deviceProfile, shot, after, dials, start, resume, quitDone, speed, reps, sensor, sessionDir,
                       store, simImu, simGimbal, seed, theme});
  }
};

/// True when the command line asks for the help or the version (options before a "--").
bool asksForHelpOrVersion(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "--") return false;
    if (a == "-h" || a == "--help" || a == "-?" || a == "--help-all" || a == "-v" || a == "--version") return true;
  }
  return false;
}

constexpr const char* kNoDisplayHint =
    "run it under a virtual X server: xvfb-run -a gimballab ... (or, for --screenshot only, with "
    "QT_QPA_PLATFORM=offscreen, which has no OpenGL for the 3D views)";

/// Why the GUI cannot find a display, or empty when it may have one: on X11 / Wayland systems
/// a display needs DISPLAY or WAYLAND_DISPLAY unless a platform is chosen (QT_QPA_PLATFORM or
/// -platform).
std::string missingDisplay(int argc, char** argv) {
#if defined(Q_OS_UNIX) && !defined(Q_OS_MACOS) && !defined(Q_OS_ANDROID)
  const auto set = [](const char* name) {
    const char* v = std::getenv(name);
    return v && *v;
  };
  if (set("QT_QPA_PLATFORM") || set("DISPLAY") || set("WAYLAND_DISPLAY")) return {};
  for (int i = 1; i < argc; ++i)
    if (std::string_view(argv[i]) == "-platform") return {};
  return "no display found (DISPLAY and WAYLAND_DISPLAY are not set)";
#else
  (void)argc;
  (void)argv;
  return {};
#endif
}

/// While the QApplication starts, a fatal message (the platform plugin cannot open the display
/// named by DISPLAY, ...) ends the program with exit status 1 and a hint instead of an abort.
QtMessageHandler g_previousHandler = nullptr;
void startupMessageHandler(QtMsgType type, const QMessageLogContext& context, const QString& message) {
  if (type != QtFatalMsg) {
    if (g_previousHandler) g_previousHandler(type, context, message);
    return;
  }
  const char* display = std::getenv("DISPLAY");
  std::fprintf(stderr, "error: the GUI could not start on display '%s' (%s); %s\n", display ? display : "",
               qPrintable(message.simplified()), kNoDisplayHint);
  std::fflush(stderr);
  std::_Exit(1);
}

}  // namespace

int main(int argc, char** argv) {
  QCoreApplication::setApplicationName(QStringLiteral("GimbalLab"));
  QCoreApplication::setOrganizationName(QStringLiteral("GimbalLab"));
  QCoreApplication::setApplicationVersion(QStringLiteral(GIMBALLAB_VERSION));
  // Help and version need no display: answered by a QCoreApplication, before the GUI exists.
  if (asksForHelpOrVersion(argc, argv)) {
    QCoreApplication core(argc, argv);
    CommandLine cl;
    cl.parser.process(core);  // prints the help or the version and exits
    return 0;
  }
  if (const std::string why = missingDisplay(argc, argv); !why.empty()) {
    std::fprintf(stderr, "error: %s; %s\n", why.c_str(), kNoDisplayHint);
    return 1;
  }
  gimballab::widgets::VtkGlWidget::setDefaultSurfaceFormat();
  g_previousHandler = qInstallMessageHandler(startupMessageHandler);
  QApplication app(argc, argv);
  qInstallMessageHandler(g_previousHandler);
  gimballab::core::io::setSessionRecordingLoader(gimballab::core::session::loadSessionRecording);
  gimballab::ui::registerBluetoothTransport();  // "ble:ADDRESS" sources (false without Qt Bluetooth)

  CommandLine cl;
  QCommandLineParser& parser = cl.parser;
  parser.process(app);
  // Qt's offscreen platform has no OpenGL: the 3D views cannot draw there and only show a
  // notice. A screenshot is rendered without them; anything else needs a display (a virtual
  // one is enough).
  if (QGuiApplication::platformName() == QLatin1String("offscreen") && !parser.isSet(cl.shot)) {
    std::fprintf(stderr, "error: the offscreen platform cannot show the 3D views; %s\n", kNoDisplayHint);
    return 1;
  }

  // The log file (XDG state folder), the theme and the font size, before any window exists.
  namespace ui = gimballab::ui;
  if (QString logError; !ui::LogFile::instance()->install(ui::LogFile::defaultPath(), &logError))
    std::fprintf(stderr, "warning: %s\n", qPrintable(logError));
  qCInfo(ui::lcApp).noquote() << "GimbalLab" << GIMBALLAB_VERSION << "started:" << QCoreApplication::arguments().join(QLatin1Char(' '));
  QString themeChoice = ui::settings::theme();
  if (parser.isSet(cl.theme)) {
    themeChoice = parser.value(cl.theme);
    if (themeChoice != QLatin1String("system") && themeChoice != QLatin1String("light") && themeChoice != QLatin1String("dark")) {
      std::fprintf(stderr, "error: --theme must be system, light or dark, not '%s'\n", qPrintable(themeChoice));
      return 2;
    }
  }
  ui::Theme::instance()->setFontScale(ui::settings::fontScale());
  ui::Theme::instance()->apply(ui::themeFromName(themeChoice));

  gimballab::ui::StartOptions opts;
  opts.mode = parser.value(cl.mode);
  if (opts.mode != QLatin1String("guided") && opts.mode != QLatin1String("replay") && opts.mode != QLatin1String("teach") &&
      opts.mode != QLatin1String("demo")) {
    std::fprintf(stderr, "error: --mode must be guided, replay, teach or demo, not '%s'\n", qPrintable(opts.mode));
    return 2;
  }
  opts.protocol = parser.value(cl.protocol);
  opts.source = parser.value(cl.source);
  opts.source_given = parser.isSet(cl.source) || parser.isSet(cl.deviceProfile);
  opts.device_profile = parser.value(cl.deviceProfile);
  if (!parser.positionalArguments().isEmpty()) opts.file = parser.positionalArguments().first();
  opts.quiet_errors = parser.isSet(cl.shot);
  opts.start_session = parser.isSet(cl.start);
  opts.resume = parser.isSet(cl.resume);
  opts.quit_when_done = parser.isSet(cl.quitDone);
  opts.sensor_id = parser.value(cl.sensor);
  opts.session_dir = parser.value(cl.sessionDir);
  opts.store_root = parser.value(cl.store);
  if (parser.isSet(cl.speed)) {
    bool ok = false;
    opts.speed = parser.value(cl.speed).toDouble(&ok);
    if (!ok || !(opts.speed > 0.0)) {
      std::fprintf(stderr, "error: --speed must be a number > 0\n");
      return 2;
    }
  }
  if (parser.isSet(cl.reps)) {
    bool ok = false;
    opts.repetitions = parser.value(cl.reps).toInt(&ok);
    if (!ok || opts.repetitions < 1) {
      std::fprintf(stderr, "error: --repetitions must be an integer >= 1\n");
      return 2;
    }
  }
  if (parser.isSet(cl.simImu) || parser.isSet(cl.simGimbal)) {
    bool ok = false;
    const qulonglong n = parser.value(cl.seed).toULongLong(&ok);
    if (!ok) {
      std::fprintf(stderr, "error: --seed must be a non-negative integer\n");
      return 2;
    }
    // The same specs as `gimballab-cli session run`: none, typical or a JSON file of errors.
    auto sp = gimballab::core::guided::simulationFromSpecs(parser.value(cl.simImu).toStdString(),
                                                           parser.value(cl.simGimbal).toStdString(), n);
    if (!sp) {
      std::fprintf(stderr, "error: %s\n", sp.error().message.c_str());
      return sp.error().kind == gimballab::core::ErrorKind::Usage ? 2 : 1;
    }
    opts.simulation = *sp;
  }

  if (opts.mode == QLatin1String("demo")) {
    // Kiosk: simulated guided sessions, their results and reports, in a loop (--quit-when-done: one).
    gimballab::ui::KioskOptions k;
    if (!opts.protocol.isEmpty()) k.protocol = opts.protocol;
    if (opts.speed > 0.0) k.speed = opts.speed;
    if (opts.simulation) k.simulation = *opts.simulation;
    if (!opts.session_dir.isEmpty()) k.out_dir = opts.session_dir;
    if (opts.quit_when_done) {
      k.loops = 1;
      k.pause_ms = 0;
      k.results_ms = 3000;  // one look at the results and at each two pages of the report
      k.page_ms = 2000;
    }
    gimballab::ui::KioskDemo kiosk(k);
    QObject::connect(&kiosk, &gimballab::ui::KioskDemo::allDone, &app, [&kiosk] { QCoreApplication::exit(kiosk.lastReport().isEmpty() ? 1 : 0); });
    kiosk.resize(1280, 800);
    if (parser.isSet(cl.shot)) {
      kiosk.show();
      gimballab::ui::scheduleScreenshot(&kiosk, parser.value(cl.shot), parser.value(cl.after).toInt());
    } else {
      kiosk.showFullScreen();
    }
    QTimer::singleShot(0, &kiosk, &gimballab::ui::KioskDemo::start);
    return app.exec();
  }
  gimballab::ui::MainWindow window(opts);
  if (parser.isSet(cl.dials)) {
    const QStringList parts = parser.value(cl.dials).split(QLatin1Char(','));
    bool ok = parts.size() == 3;
    double v[3] = {0, 0, 0};
    for (int i = 0; ok && i < 3; ++i) v[i] = parts[i].toDouble(&ok);
    if (!ok) {
      std::fprintf(stderr, "error: --dials expects three numbers BEARING,OUTER,INNER in degrees\n");
      return 2;
    }
    window.gimbalPage()->setDials({v[0], v[1], v[2]}, false);
    window.tabs()->setCurrentWidget(window.gimbalPage());
  }
  window.show();
  if (parser.isSet(cl.shot)) {
    bool ok = false;
    const int ms = parser.value(cl.after).toInt(&ok);
    if (!ok || ms < 0) {
      std::fprintf(stderr, "error: --after-ms must be a non-negative integer\n");
      return 2;
    }
    gimballab::ui::scheduleScreenshot(&window, parser.value(cl.shot), ms);
  }
  return app.exec();
}
