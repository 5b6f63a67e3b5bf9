// The report of a folder of results: what it collects, its CSV tables (quoted, full precision,
// the same as core writes them) and the PDF.
#include <QApplication>
#include <QtTest>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/calibration/calibration_info.hpp"
#include "core/calibration/calibration_report.hpp"
#include "core/calibration/section_source.hpp"
#include "core/evaluation/evaluation.hpp"
#include "core/evaluation/evaluation_tables.hpp"
#include "core/json_text.hpp"
#include "core/protocols/protocol_simulator.hpp"
#include "test_paths.hpp"
#include "ui/report_writer.hpp"

namespace fs = std::filesystem;
namespace core = gimballab::core;
namespace cal = gimballab::core::calibration;
namespace ev = gimballab::core::evaluation;
namespace pr = gimballab::core::protocols;

namespace {
std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}
}  // namespace

class TestReportWriter : public QObject {
  Q_OBJECT
 private slots:
  void initTestCase() {
    m_dir = gimballab::test::tempPath("report", "results");
    fs::remove_all(m_dir);
    fs::create_directories(m_dir);
    // A calibration with its quality figures, under a name that needs quoting in CSV.
    auto ferraris = pr::findProtocol("ferraris-gimbal");
    QVERIFY(ferraris.has_value());
    gimballab::core::gimbal::SimulationParams sp;
    sp.seed = 2;
    sp.imu = gimballab::core::gimbal::ImuErrors::typical(2);
    const auto sim = pr::simulateProtocol(*ferraris, sp);
    cal::SectionRequest req;
    req.use_annotated = false;
    auto sections = cal::chooseSections(sim.recording, req);
    QVERIFY2(sections.has_value(), sections ? "" : sections.error().message.c_str());
    auto r = cal::computeFerraris(sim.recording, sections->sections);
    QVERIFY(r.has_value());
    m_outcome = cal::makeCalibrationOutcome(*r, sections->origin, sections->description);
    QVERIFY(
        cal::writeCalibrationFile(m_outcome.result.info, (fs::path(m_dir) / "cal,1.json").string())
            .has_value());
    std::ofstream(fs::path(m_dir) / "cal,1.quality.json")
        << gimballab::core::jsonText(cal::qualityToJson(m_outcome.result, m_outcome.grades), 2);
    // An evaluation folder of a sensor whose label needs quoting.
    auto steps = pr::findProtocol("steps18-roll");
    QVERIFY(steps.has_value());
    std::vector<ev::EvaluationInput> in(1);
    gimballab::core::gimbal::SimulationParams ideal;
    ideal.seed = 3;
    in[0].recording = pr::simulateProtocol(*steps, ideal).recording;
    in[0].sensor = "left, \"A\"";
    auto e = ev::evaluate(in, *steps, {});
    QVERIFY2(e.has_value(), e ? "" : e.error().message.c_str());
    m_eval = *e;
    QVERIFY(
        ev::writeEvaluationFolder((fs::path(m_dir) / "eval").string(), m_eval, ev::inputLabels(in))
            .has_value());
    // A summary that is broken: left out with a note naming it.
    fs::create_directories(fs::path(m_dir) / "broken");
    std::ofstream(fs::path(m_dir) / "broken" / "summary.json")
        << R"({"protocol": "x", "tables": [{"n_steps": "many"}]})";
  }

  void cleanupTestCase() { fs::remove_all(m_dir); }

  void collectsAndWritesQuotedFullPrecisionCsv() {
    auto inputs = gimballab::ui::collectReportInputs(m_dir);
    QVERIFY2(inputs.has_value(), inputs ? "" : inputs.error().message.c_str());
    QCOMPARE(inputs->calibrations.size(), std::size_t{1});
    QCOMPARE(inputs->evaluations.size(), std::size_t{1});
    QVERIFY(inputs->calibrations[0].quality.contains("grade"));
    bool brokenNamed = false;
    for (const auto& n : inputs->notes)
      brokenNamed |=
          n.find("broken") != std::string::npos && n.find("n_steps") != std::string::npos;
    QVERIFY(brokenNamed);

    const fs::path out = fs::path(m_dir) / "tables";
    auto w = gimballab::ui::writeReportCsv(*inputs, out.string());
    QVERIFY2(w.has_value(), w ? "" : w.error().message.c_str());
    const std::string cals = slurp(out / "calibrations.csv");
    QCOMPARE(QString::fromStdString(cals.substr(0, cals.find('\n'))),
             QStringLiteral("calibration,matrix,row,col,value"));
    const auto& info = m_outcome.result.info;
    const std::string k00 = "\n\"cal,1.json\",K_a,0,0," + core::formatShortest(info.K_a(0, 0)) + "\n";
    QVERIFY2(cals.find(k00) != std::string::npos, cals.substr(0, 200).c_str());
    QCOMPARE(std::count(cals.begin(), cals.end(), '\n'), 1 + 5 * 9 + 2 * 3);
    // The evaluation summary is exactly what core writes into the evaluation folder.
    QCOMPARE(QString::fromStdString(slurp(out / "steps18-roll_summary.csv")),
             QString::fromStdString(ev::summaryCsv(m_eval)));
    QVERIFY(slurp(out / "steps18-roll_summary.csv").find("\n\"left, \"\"A\"\"\",gyro,") !=
            std::string::npos);
  }

  void writesThePdf() {
    auto inputs = gimballab::ui::collectReportInputs(m_dir);
    QVERIFY(inputs.has_value());
    const fs::path pdf = fs::path(m_dir) / "report.pdf";
    auto w = gimballab::ui::writeReportPdf(*inputs, pdf.string());
    QVERIFY2(w.has_value(), w ? "" : w.error().message.c_str());
    QCOMPARE(QString::fromStdString(slurp(pdf).substr(0, 4)), QStringLiteral("%PDF"));
    QVERIFY(fs::file_size(pdf) > 10000);
  }

 private:
  std::string m_dir;
  cal::CalibrationOutcome m_outcome;
  ev::EvaluationResult m_eval;
};

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  TestReportWriter t;
  return QTest::qExec(&t, argc, argv);
}

#include "test_report_writer.moc"
