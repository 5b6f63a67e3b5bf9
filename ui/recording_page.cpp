#include "ui/recording_page.hpp"

#include "core/sample_timing.hpp"

#include <QCoreApplication>
#include <QFileInfo>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QListWidget>
#include <QRegularExpression>
#include <QSplitter>
#include <QVBoxLayout>

#include "core/math/rotation.hpp"
#include "ui/theme.hpp"
#include "widgets/time_series_plot.hpp"

namespace gimballab::ui {

namespace {
/// A unit as the user reads it.
QString pretty(const std::string& unit) {
  if (unit == "m/s^2") return QStringLiteral("m/s²");
  if (unit == "deg/s") return QStringLiteral("°/s");
  return QString::fromStdString(unit);
}

/// The unit the gyroscope plot shows: rad/s is drawn in °/s, anything else as it is.
QString shownGyrUnit(const core::Recording& r) {
  return r.units.gyr == "rad/s" ? QStringLiteral("°/s") : pretty(r.units.gyr);
}
QString shownMagUnit(const core::Recording& r) {
  return r.format == "hdf5-broad" ? QStringLiteral("µT") : QCoreApplication::translate("RecordingPage", "raw");
}
bool hasMag(const core::Recording& r) { return r.mag_uT.size() == r.n() && r.n() > 0; }

QString shownAccGyr(const core::Recording& r) {
  return QStringLiteral("acc %1 · gyr %2").arg(pretty(r.units.acc), shownGyrUnit(r));
}
}  // namespace

QString RecordingPage::shownUnits(const core::Recording& r) {
  QString s = shownAccGyr(r);
  if (hasMag(r)) s += QStringLiteral(" · mag %1").arg(shownMagUnit(r));
  return s;
}

QString RecordingPage::fileUnits(const core::Recording& r) {
  QString file;
  auto dialect = r.metadata.find("csv_dialect");
  if (r.format == "nilspod") {
    file = tr("raw counts; factory scaling to m/s² and °/s applied");
  } else if (r.format == "hdf5-broad") {
    file = QStringLiteral("acc m/s² · gyr rad/s · mag µT");
  } else if (r.format == "session") {
    file = QStringLiteral("acc %1 · gyr %2").arg(pretty(r.units.acc), pretty(r.units.gyr));
  } else if (r.format == "csv" && dialect != r.metadata.end() && dialect->second == "nilspodlib" && r.units.isSi()) {
    file = QStringLiteral("acc m/s² · gyr °/s");  // NilsPodLib's convention
  } else if (!r.units.isSi()) {
    file = QStringLiteral("acc %1 · gyr %2").arg(pretty(r.units.acc), pretty(r.units.gyr));
  }
  // Only where the file differs from what the plots show.
  return file == shownAccGyr(r) ? QString() : file;
}

RecordingPage::RecordingPage(QWidget* parent) : QWidget(parent) {
  m_summary = new QLabel(this);
  m_summary->setTextFormat(Qt::RichText);
  m_summary->setTextInteractionFlags(Qt::TextSelectableByMouse);
  m_summary->setAlignment(Qt::AlignTop | Qt::AlignLeft);
  m_summary->setWordWrap(true);
  m_warnings = new QListWidget(this);
  m_warnings->setWordWrap(true);
  m_warnings->setAlternatingRowColors(true);
  auto* summaryBox = new QGroupBox(tr("Recording"), this);
  auto* sl = new QVBoxLayout(summaryBox);
  sl->addWidget(m_summary);
  auto* warnBox = new QGroupBox(tr("Warnings"), this);
  auto* wl = new QVBoxLayout(warnBox);
  wl->addWidget(m_warnings);
  auto* side = new QWidget(this);
  auto* sideLayout = new QVBoxLayout(side);
  sideLayout->setContentsMargins(0, 0, 0, 0);
  sideLayout->addWidget(summaryBox, 0);
  sideLayout->addWidget(warnBox, 1);
  side->setMinimumWidth(300);
  side->setMaximumWidth(420);

  m_acc = new widgets::TimeSeriesPlot(tr("Accelerometer"), tr("acc (m/s²)"), this);
  m_gyr = new widgets::TimeSeriesPlot(tr("Gyroscope"), tr("gyr (°/s)"), this);
  m_mag = new widgets::TimeSeriesPlot(tr("Magnetometer"), tr("mag"), this);
  m_acc->linkTimeAxis(m_gyr);
  m_gyr->linkTimeAxis(m_mag);
  m_mag->hide();
  m_empty = new QLabel(tr("<h3>No recording open</h3><p>Open a NilsPod <tt>.bin</tt>, a recording CSV, a BROAD "
                          "<tt>.hdf5</tt> trial or a session file with <b>File › Open</b> (Ctrl+O), or drop it "
                          "onto the window.</p>"),
                       this);
  m_empty->setAlignment(Qt::AlignCenter);
  auto* plots = new QWidget(this);
  auto* pl = new QVBoxLayout(plots);
  pl->setContentsMargins(0, 0, 0, 0);
  pl->addWidget(m_empty);
  pl->addWidget(m_acc, 1);
  pl->addWidget(m_gyr, 1);
  pl->addWidget(m_mag, 1);
  auto* layout = new QHBoxLayout(this);
  layout->addWidget(side);
  layout->addWidget(plots, 1);
  m_acc->hide();
  m_gyr->hide();
  // The summary's names are drawn in the theme's muted colour.
  connect(Theme::instance(), &Theme::changed, this, [this] {
    if (m_rec) showSummary();
  });
}

void RecordingPage::setRecording(std::shared_ptr<const core::Recording> rec) {
  m_rec = std::move(rec);
  const core::Recording& r = *m_rec;
  m_empty->hide();
  m_acc->show();
  m_gyr->show();
  // The axis labels say the units drawn (as shownUnits() does).
  m_acc->setValueLabel(tr("acc (%1)").arg(pretty(r.units.acc)));
  m_gyr->setValueLabel(tr("gyr (%1)").arg(shownGyrUnit(r)));
  m_acc->setData(r.t_s, r.acc_m_s2, 1.0, {"acc_x", "acc_y", "acc_z"});
  m_gyr->setData(r.t_s, r.gyr_rad_s, r.units.gyr == "rad/s" ? core::math::kDegPerRad : 1.0, {"gyr_x", "gyr_y", "gyr_z"});
  if (hasMag(r)) {
    m_mag->setData(r.t_s, r.mag_uT, 1.0, {"mag_x", "mag_y", "mag_z"});
    m_mag->setValueLabel(tr("mag (%1)").arg(shownMagUnit(r)));
    m_mag->show();
  } else {
    m_mag->hide();
  }

  showSummary();
}

void RecordingPage::showSummary() {
  const core::Recording& r = *m_rec;
  const QString muted = Theme::instance()->mutedTextColour().name();
  auto row = [&muted](const QString& k, const QString& v) {
    return QStringLiteral("<tr><td style='color:%3; padding-right:10px'>%1</td><td><b>%2</b></td></tr>")
        .arg(k, v.toHtmlEscaped(), muted);
  };
  QString html = QStringLiteral("<table>");
  html += row(tr("File"), QFileInfo(QString::fromStdString(r.source_path)).fileName());
  html += row(tr("Format"), QString::fromStdString(r.format));
  auto meta = [&](const char* key) {
    auto it = r.metadata.find(key);
    return it == r.metadata.end() ? QString() : QString::fromStdString(it->second);
  };
  if (!meta("firmware").isEmpty()) html += row(tr("Firmware"), meta("firmware"));
  if (!r.sensor_id.empty()) html += row(tr("Sensor"), QString::fromStdString(r.sensor_id));
  html += row(tr("Rate"), tr("%1 Hz").arg(r.rate_hz, 0, 'g', 6));
  html += row(tr("Samples"), QString::number(r.n()));
  html += row(tr("Duration"), tr("%1 s").arg(r.duration_s(), 0, 'f', 2));
  html += row(tr("Time stamps"), QString::fromStdString(core::timingSummary(core::analyseTiming(r))));
  QStringList sensors{QStringLiteral("acc"), QStringLiteral("gyr")};
  if (!r.mag_uT.empty()) sensors << QStringLiteral("mag");
  for (const auto& [name, values] : r.extra) sensors << QString::fromStdString(name);
  if (!r.ref_q_ES.empty()) sensors << tr("reference orientation");
  if (!r.true_q_ES.empty()) sensors << tr("ground truth");
  html += row(tr("Channels"), sensors.join(QStringLiteral(", ")));
  html += row(tr("Units shown"), shownUnits(r));
  if (const QString file = fileUnits(r); !file.isEmpty()) html += row(tr("Units in file"), file);
  if (!r.start_time_utc.empty()) html += row(tr("Start (UTC)"), QString::fromStdString(r.start_time_utc));
  if (!meta("acc_range_g").isEmpty()) html += row(tr("Ranges"), tr("±%1 g, ±%2 °/s").arg(meta("acc_range_g"), meta("gyro_range_dps")));
  html += QStringLiteral("</table>");
  m_summary->setText(html);
  m_warnings->clear();
  for (const auto& w : r.warnings) m_warnings->addItem(QString::fromStdString(w.message));
  if (r.warnings.empty()) m_warnings->addItem(tr("none"));
}

QString RecordingPage::summaryText() const {
  QString s = m_summary->text();
  s.remove(QRegularExpression(QStringLiteral("<[^>]*>")));
  return s;
}

}  // namespace gimballab::ui
