// The GUI's recording loader service: results after load() returns and in order, the units
// question asked again only when the answer changes, cancel that never delivers a recording,
// and a service destroyed in the middle of a read.
#include <QApplication>
#include <QElapsedTimer>
#include <QFile>
#include <QPointer>
#include <QProgressDialog>
#include <QPushButton>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QThread>
#include <QtTest>
#include <optional>
#include <vector>

#include "test_paths.hpp"
#include "ui/recording_loader_service.hpp"

using gimballab::core::Recording;
using gimballab::core::Result;
using gimballab::core::io::LoadOptions;
using gimballab::test::testData;
using gimballab::ui::RecordingLoaderService;

namespace {

QString nilspodBin() {
  return QString::fromStdString(testData("nilspod/18_0_sample/NilsPodX-6F13_20210109_162824.bin"));
}
QString nilspodCsv() {
  return QString::fromStdString(
      testData("nilspod/18_0_sample/NilsPodX-6F13_20210109_162824_data.csv"));
}
QString imucalCsv() { return QString::fromStdString(testData("imucal/annotated_session.csv")); }

/// A recording CSV of about `mb` megabytes: far more than the reader gets through before a
/// cancel right after the start.
bool writeBigCsv(const QString& path, int mb) {
  QFile f(path);
  if (!f.open(QIODevice::WriteOnly)) return false;
  QByteArray chunk = "t_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,gyr_x_rad_s,gyr_y_rad_s,gyr_z_rad_s\n";
  for (int i = 0; f.size() + chunk.size() < qint64{mb} << 20; ++i) {
    chunk +=
        QByteArray::number(i * 0.005, 'f', 3) + ",0.0125,-0.25,9.8125,0.001953125,-0.5,0.0625\n";
    if (chunk.size() > (1 << 20)) {
      if (f.write(chunk) != chunk.size()) return false;
      chunk.clear();
    }
  }
  return f.write(chunk) == chunk.size();
}

LoadOptions units(double rate_hz) {
  LoadOptions o;
  o.from_acc_unit = "a.u.";
  o.from_gyr_unit = "a.u.";
  o.rate_hz = rate_hz;
  return o;
}

/// What one load delivered.
struct Outcome {
  bool called = false;
  bool value = false;
  QString kind;  ///< the error kind (core::toString), empty for a recording
  std::string message;
  std::size_t samples = 0;
  double rate_hz = 0;
};

RecordingLoaderService::Done into(Outcome& out, std::vector<int>* order = nullptr, int id = 0) {
  return [&out, order, id](Result<Recording> r) {
    out.called = true;
    out.value = r.has_value();
    if (r) {
      out.samples = r->n();
      out.rate_hz = r->rate_hz;
    } else {
      const std::string_view k = gimballab::core::toString(r.error().kind);
      out.kind = QString::fromUtf8(k.data(), static_cast<qsizetype>(k.size()));
      out.message = r.error().message;
    }
    if (order) order->push_back(id);
  };
}

}  // namespace

class TestLoaderService : public QObject {
  Q_OBJECT
 private slots:
  void init() {
    GIMBALLAB_QSKIP_WITHOUT_TEST_DATA("nilspod/18_0_sample/NilsPodX-6F13_20210109_162824.bin",
                                      "imucal/annotated_session.csv");
  }

  void deliversAfterReturningOneAtATimeInOrder() {
    QWidget owner;
    auto* loader = new RecordingLoaderService(&owner);
    QSignalSpy started(loader, &RecordingLoaderService::loadStarted);
    Outcome a, b;
    std::vector<int> order;
    loader->load(nilspodBin(), {}, into(a, &order, 1));
    loader->load(nilspodCsv(), {}, into(b, &order, 2));
    // Nothing is delivered inside load(); the second file waits for the first.
    QVERIFY(!a.called && !b.called);
    QVERIFY(loader->busy());
    QCOMPARE(loader->currentPath(), nilspodBin());
    QCOMPARE(started.count(), 1);
    QTRY_VERIFY_WITH_TIMEOUT(b.called, 30000);
    QCOMPARE(order, (std::vector<int>{1, 2}));
    QVERIFY2(a.value, a.message.c_str());
    QVERIFY2(b.value, b.message.c_str());
    QCOMPARE(a.samples, std::size_t{635});
    QCOMPARE(b.samples, std::size_t{635});
    QCOMPARE(started.count(), 2);
    QVERIFY(!loader->busy());
    QVERIFY(loader->currentPath().isEmpty());
    QTRY_VERIFY(owner.findChild<QProgressDialog*>() == nullptr);  // each read's dialog is gone
  }

  void asksForUnitsOnGuiThreadAndAgainOnlyWhenTheAnswerChanges() {
    QWidget owner;
    RecordingLoaderService loader(&owner);
    // Units but no rate, twice: the same answer again ends it with the reader's Rate error.
    std::vector<QString> whys;
    std::vector<LoadOptions> tried;
    bool onGuiThread = true;
    loader.setOptionsProvider([&](const QString& path, const QString& why,
                                  const LoadOptions& t) -> std::optional<LoadOptions> {
      onGuiThread =
          onGuiThread && QThread::currentThread() == qApp->thread() && path == imucalCsv();
      whys.push_back(why);
      tried.push_back(t);
      return units(0.0);
    });
    Outcome refused;
    loader.load(imucalCsv(), {}, into(refused));
    QTRY_VERIFY_WITH_TIMEOUT(refused.called, 30000);
    QVERIFY(onGuiThread);
    QCOMPARE(whys.size(), std::size_t{2});
    QVERIFY2(whys[0].contains(QLatin1String("declare the units")), qPrintable(whys[0]));
    QVERIFY2(whys[1].contains(QLatin1String("sampling rate")), qPrintable(whys[1]));
    QVERIFY(tried[0].from_acc_unit.empty());  // the provider sees what was tried
    QCOMPARE(tried[1].from_acc_unit, std::string("a.u."));
    QVERIFY(!refused.value);
    QCOMPARE(refused.kind, QStringLiteral("rate"));

    // The rate on the second question: loaded, after two questions.
    whys.clear();
    loader.setOptionsProvider(
        [&](const QString&, const QString& why, const LoadOptions&) -> std::optional<LoadOptions> {
          whys.push_back(why);
          return units(whys.size() == 1 ? 0.0 : 204.8);
        });
    Outcome loaded;
    loader.load(imucalCsv(), {}, into(loaded));
    QTRY_VERIFY_WITH_TIMEOUT(loaded.called, 30000);
    QVERIFY2(loaded.value, loaded.message.c_str());
    QCOMPARE(whys.size(), std::size_t{2});
    QCOMPARE(loaded.rate_hz, 204.8);

    // Options that are enough from the start: no question.
    whys.clear();
    Outcome direct;
    loader.load(imucalCsv(), units(204.8), into(direct));
    QTRY_VERIFY_WITH_TIMEOUT(direct.called, 30000);
    QVERIFY(direct.value);
    QVERIFY(whys.empty());
  }

  void withoutAProviderTheUnitsErrorIsDelivered() {
    RecordingLoaderService loader;
    loader.setOptionsProvider({});
    Outcome out;
    loader.load(imucalCsv(), {}, into(out));
    QTRY_VERIFY_WITH_TIMEOUT(out.called, 30000);
    QVERIFY(!out.value);
    QCOMPARE(out.kind, QStringLiteral("units"));
  }

  void aCancelledUnitsQuestionIsACancelledLoad() {
    RecordingLoaderService loader;
    loader.setOptionsProvider(
        [](const QString&, const QString&, const LoadOptions&) { return std::nullopt; });
    Outcome out;
    loader.load(imucalCsv(), {}, into(out));
    QTRY_VERIFY_WITH_TIMEOUT(out.called, 30000);
    QVERIFY(!out.value);
    QCOMPARE(out.kind, QStringLiteral("cancelled"));
  }

  void cancelDeliversCancelledForTheRunningAndTheQueuedLoads() {
    QTemporaryDir dir;
    const QString big = dir.filePath(QStringLiteral("big.csv"));
    QVERIFY(writeBigCsv(big, 40));
    QWidget owner;
    RecordingLoaderService loader(&owner);
    Outcome running, queued;
    loader.load(big, {}, into(running));
    loader.load(nilspodBin(), {}, into(queued));
    loader.cancel();
    QVERIFY(queued.called);  // never started
    QCOMPARE(queued.kind, QStringLiteral("cancelled"));
    QTRY_VERIFY_WITH_TIMEOUT(running.called, 30000);
    QVERIFY(!running.value);
    QCOMPARE(running.kind, QStringLiteral("cancelled"));
    QVERIFY(!loader.busy());

    // The progress dialog's Cancel button does the same.
    QSignalSpy asked(&loader, &RecordingLoaderService::cancelRequested);
    Outcome viaDialog;
    loader.load(big, {}, into(viaDialog));
    auto* dialog = owner.findChild<QProgressDialog*>();
    QVERIFY(dialog != nullptr);
    QCOMPARE(dialog->maximum(), 100);
    auto* button = dialog->findChild<QPushButton*>();
    QVERIFY(button != nullptr);
    button->click();
    QCOMPARE(asked.count(), 1);
    QCOMPARE(asked.first().first().toString(), big);
    QTRY_VERIFY_WITH_TIMEOUT(viaDialog.called, 30000);
    QVERIFY(!viaDialog.value);
    QCOMPARE(viaDialog.kind, QStringLiteral("cancelled"));
    QTRY_VERIFY(owner.findChild<QProgressDialog*>() == nullptr);
  }

  void theProgressDialogShowsOnlyAfterTheDelay() {
    QTemporaryDir dir;
    const QString big = dir.filePath(QStringLiteral("big.csv"));
    QVERIFY(writeBigCsv(big, 40));
    QWidget owner;
    owner.show();
    RecordingLoaderService loader(&owner);
    loader.setProgressDelay(300);
    Outcome out;
    QElapsedTimer clock;
    clock.start();
    loader.load(big, {}, into(out));
    QPointer<QProgressDialog> dialog = owner.findChild<QProgressDialog*>();
    QVERIFY(dialog != nullptr);
    QVERIFY(!dialog->isVisible());  // not at once
    QTRY_VERIFY_WITH_TIMEOUT(out.called || (dialog && dialog->isVisible()), 10000);
    if (out.called) QSKIP("the read ended before the dialog's delay");
    QVERIFY2(clock.elapsed() >= 300, qPrintable(QString::number(clock.elapsed())));
    QCOMPARE(dialog->windowModality(), Qt::WindowModal);
    loader.cancel();
    QTRY_VERIFY_WITH_TIMEOUT(out.called, 30000);
    QCOMPARE(out.kind, QStringLiteral("cancelled"));
    QTRY_VERIFY(dialog == nullptr);
  }

  void destroyedWhileReadingStopsTheReaderAndCallsNothing() {
    QTemporaryDir dir;
    const QString big = dir.filePath(QStringLiteral("big.csv"));
    QVERIFY(writeBigCsv(big, 40));
    Outcome out;
    {
      QWidget owner;
      auto* loader = new RecordingLoaderService(&owner);
      loader->load(big, {}, into(out));
      loader->load(nilspodBin(), {}, into(out));
    }
    QTest::qWait(100);
    QVERIFY(!out.called);
  }
};

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  TestLoaderService t;
  return QTest::qExec(&t, argc, argv);
}

#include "test_loader_service.moc"
