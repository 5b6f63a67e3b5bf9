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
  QCommandLineOption start(QStringLiteral("start"), QStringLiteral("Guided mode: start the session right away"));
  QCommandLineOption resume(QStringLiteral("resume"), QStringLiteral("Guided mode: resume the newest interrupted session without asking"));
  QCommandLineOption quitDone(QStringLiteral("quit-when-done"), QStringLiteral("Guided mode: exit when the session ends (status 0 when its results were saved)"));
  QCommandLineOption speed(QStringLiteral("speed"), QStringLiteral("Simulated operator's speed factor (default 1)"), QStringLiteral("x"));
  QCommandLineOption reps(QStringLiteral("repetitions"), QStringLiteral("Repetitions of the protocol"), QStringLiteral("n"));
  QCommandLineOption sensor(QStringLiteral("sensor"), QStringLiteral("Sensor id of the session"), QStringLiteral("id"));
  QCommandLineOption sessionDir(QStringLiteral("session-dir"), QStringLiteral("Folder of the session files"), QStringLiteral("dir"));
  QCommandLineOption store(QStringLiteral("store"), QStringLiteral("Calibration store folder"), QStringLiteral("dir"));
  QCommandLineOption simImu(QStringLiteral("sim-imu"), QStringLiteral("Simulated sensor's errors: none (default) or typical"), QStringLiteral("errors"));
  QCommandLineOption simGimbal(QStringLiteral("sim-gimbal"), QStringLiteral("Simulated gimbal's construction errors: none (default) or typical"), QStringLiteral("errors"));
  QCommandLineOption seed(QStringLiteral("seed"), QStringLiteral("Seed of the simulated errors and noise"), QStringLiteral("n"), QStringLiteral("1"));
  parser.addOptions({mode, protocol, source, shot, after, dials, start, resume, quitDone, speed, reps, sensor, sessionDir,
                     store, simImu, simGimbal, seed});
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
  opts.start_session = parser.isSet(start);
  opts.resume = parser.isSet(resume);
  opts.quit_when_done = parser.isSet(quitDone);
  opts.sensor_id = parser.value(sensor);
  opts.session_dir = parser.value(sessionDir);
  opts.store_root = parser.value(store);
  if (parser.isSet(speed)) {
    bool ok = false;
    opts.speed = parser.value(speed).toDouble(&ok);
    if (!ok || !(opts.speed > 0.0)) {
      std::fprintf(stderr, "error: --speed must be a number > 0\n");
      return 2;
    }
  }
  if (parser.isSet(reps)) {
    bool ok = false;
    opts.repetitions = parser.value(reps).toInt(&ok);
    if (!ok || opts.repetitions < 1) {
      std::fprintf(stderr, "error: --repetitions must be an integer >= 1\n");
      return 2;
    }
  }
  if (parser.isSet(simImu) || parser.isSet(simGimbal)) {
    bool ok = false;
    const qulonglong n = parser.value(seed).toULongLong(&ok);
    if (!ok) {
      std::fprintf(stderr, "error: --seed must be a non-negative integer\n");
      return 2;
    }
    gimballab::core::gimbal::SimulationParams sp;
    sp.seed = n;
    for (const auto& [opt, name] : {std::pair{&simImu, "--sim-imu"}, std::pair{&simGimbal, "--sim-gimbal"}}) {
      const QString v = parser.value(*opt);
      if (!v.isEmpty() && v != QLatin1String("none") && v != QLatin1String("typical")) {
        std::fprintf(stderr, "error: %s must be none or typical, not '%s'\n", name, qPrintable(v));
        return 2;
      }
    }
    if (parser.value(simImu) == QLatin1String("typical")) sp.imu = gimballab::core::gimbal::ImuErrors::typical(n);
    if (parser.value(simGimbal) == QLatin1String("typical"))
      sp.gimbal = gimballab::core::gimbal::GimbalErrors::typical(n + 100);
    opts.simulation = sp;
  }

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
