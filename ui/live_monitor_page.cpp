#include "ui/live_monitor_page.hpp"

#include <QComboBox>
#include <QDateTime>
#include <QDir>
#include <QFileInfo>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QPainter>
#include <QPushButton>
#include <QTimer>
#include <QVBoxLayout>
#include <algorithm>
#include <array>
#include <filesystem>

#include "core/guided/guided_session.hpp"
#include "core/guided/source_factory.hpp"
#include "core/protocols/protocol.hpp"
#include "core/session/session_writer.hpp"
#include "ui/app_settings.hpp"
#include "ui/stream_source.hpp"
#include "widgets/time_series_plot.hpp"

namespace gimballab::ui {

namespace {
namespace gd = core::guided;
QString q(const std::string& s) { return QString::fromStdString(s); }
constexpr double kWindow_s = 10.0;     // plots show the last 10 s
constexpr double kDegPerRad = 57.29577951308232;
/// The page's remembered choices (settings::pageValue): the last source and device profile.
const QString kPage = QStringLiteral("monitor");
}  // namespace

LiveMonitorPage::LiveMonitorPage(QWidget* parent) : QWidget(parent) {
  m_sessionDir = QDir::home().filePath(QStringLiteral("GimbalLab/monitor"));
  auto* outer = new QVBoxLayout(this);
  auto* top = new QHBoxLayout;
  m_spec = new QComboBox(this);
  m_spec->setEditable(true);
  m_spec->addItems({QStringLiteral("simulator"), QStringLiteral("udp:5005"), QStringLiteral("serial:/dev/ttyUSB0"),
                    QStringLiteral("replay:"), QStringLiteral("ble:")});
  m_spec->setToolTip(tr("simulator, udp:PORT, serial:DEVICE, replay:FILE or ble:ADDRESS"));
  m_spec->setMinimumContentsLength(28);
  m_profile = new QComboBox(this);
  m_profile->addItem(tr("generic (g, deg/s, 100 Hz)"), QString());
  for (const auto& e : gd::listDeviceProfiles())
    if (e.problem.empty()) m_profile->addItem(q(e.name), q(e.path));
  m_connect = new QPushButton(tr("Connect"), this);
  top->addWidget(new QLabel(tr("Source"), this));
  top->addWidget(m_spec, 2);
  top->addWidget(new QLabel(tr("Device profile"), this));
  top->addWidget(m_profile, 2);
  top->addWidget(m_connect);
  outer->addLayout(top);

  auto* rec = new QHBoxLayout;
  m_record = new QPushButton(tr("Record"), this);
  m_markerText = new QLineEdit(this);
  m_markerText->setPlaceholderText(tr("marker text, e.g. \"start of turn\""));
  m_marker = new QPushButton(tr("Set marker"), this);
  m_openReplay = new QPushButton(tr("Open in replay"), this);
  rec->addWidget(m_record);
  rec->addWidget(m_markerText, 2);
  rec->addWidget(m_marker);
  rec->addWidget(m_openReplay);
  outer->addLayout(rec);

  m_status = new QLabel(tr("Not connected."), this);
  m_status->setWordWrap(true);
  m_statsLabel = new QLabel(this);
  m_statsLabel->setWordWrap(true);
  m_statsLabel->setStyleSheet(QStringLiteral("QLabel { font-size:12pt; padding:4px; }"));
  outer->addWidget(m_status);
  outer->addWidget(m_statsLabel);

  auto* body = new QHBoxLayout;
  auto* plots = new QVBoxLayout;
  m_accPlot = new widgets::TimeSeriesPlot(tr("Accelerometer"), tr("m/s²"), this);
  m_gyrPlot = new widgets::TimeSeriesPlot(tr("Gyroscope"), tr("deg/s"), this);
  m_gyrPlot->linkTimeAxis(m_accPlot);
  plots->addWidget(m_accPlot, 1);
  plots->addWidget(m_gyrPlot, 1);
  body->addLayout(plots, 3);
  auto* right = new QVBoxLayout;
  right->addWidget(new QLabel(tr("<b>Orientation (VQF)</b>"), this));
  m_view = new OrientationView(this);
  right->addWidget(m_view, 1);
  body->addLayout(right, 2);
  outer->addLayout(body, 1);

  m_frame = new QTimer(this);
  m_frame->setInterval(1000 / kMaxFps + 1);  // at most kMaxFps redraws per second
  connect(m_frame, &QTimer::timeout, this, [this] {
    if (m_dirty) redraw();
  });
  m_frame->start();

  connect(m_connect, &QPushButton::clicked, this, [this] {
    if (connected())
      disconnectSource();
    else
      connectSource(m_spec->currentText());
  });
  connect(m_profile, &QComboBox::currentIndexChanged, this, [this] {
    m_profilePath = m_profile->currentData().toString();
    settings::setPageValue(kPage, QStringLiteral("profile"), m_profilePath);
  });
  connect(m_record, &QPushButton::clicked, this, [this] {
    if (recording())
      stopRecording();
    else
      startRecording();
  });
  connect(m_marker, &QPushButton::clicked, this, [this] { addMarker(m_markerText->text()); });
  connect(m_markerText, &QLineEdit::returnPressed, this, [this] { addMarker(m_markerText->text()); });
  connect(m_openReplay, &QPushButton::clicked, this, [this] {
    if (!m_lastPath.isEmpty()) emit openInReplay(m_lastPath);
  });
  // The last source and profile of an earlier page; a profile file that is gone (or no longer
  // listed) leaves the generic one.
  if (const QString spec = settings::pageValue(kPage, QStringLiteral("source")).toString(); !spec.isEmpty())
    m_spec->setEditText(spec);
  if (const QString profile = settings::pageValue(kPage, QStringLiteral("profile")).toString();
      !profile.isEmpty() && QFileInfo::exists(profile) && m_profile->findData(profile) >= 0)
    setDeviceProfile(profile);
  updateButtons();
}

LiveMonitorPage::~LiveMonitorPage() {
  stopRecording();
  disconnectSource();
}

void LiveMonitorPage::fail(const QString& msg) {
  m_lastError = msg;
  m_status->setText(msg);
  m_status->setStyleSheet(QStringLiteral("color:#b71c1c;"));
}

bool LiveMonitorPage::connected() const { return m_source != nullptr; }
void LiveMonitorPage::setDeviceProfile(const QString& path) {
  m_profilePath = path;
  const int i = m_profile->findData(path);
  if (i >= 0) m_profile->setCurrentIndex(i);
}
void LiveMonitorPage::setSessionDir(const QString& dir) { m_sessionDir = dir; }
QString LiveMonitorPage::sessionDir() const { return m_sessionDir; }
bool LiveMonitorPage::recording() const { return m_writer != nullptr; }

bool LiveMonitorPage::connectSource(const QString& specText) {
  m_lastError.clear();
  disconnectSource();
  auto src = gd::SourceSettings::fromSpec(specText.trimmed().toStdString());
  if (!src) {
    fail(q(src.error().message));
    return false;
  }
  if (src->kind == gd::SourceKind::Internal) {
    fail(tr("The live monitor shows live data; a sensor that records internally has none."));
    return false;
  }
  gd::GuidedSessionSetup setup;
  setup.source = *src;
  setup.source.speed = m_speed;
  setup.source.device_profile = m_profilePath.toStdString();
  // The simulator needs something to do: its operator runs the gimbal calibration protocol.
  setup.protocol = "ferraris-gimbal";
  setup.repetitions = 1;
  auto protocol = core::protocols::findProtocol(setup.protocol);
  if (!protocol) {
    fail(q(protocol.error().message));
    return false;
  }
  auto stream = gd::makeSource(setup, *protocol);
  if (!stream) {
    fail(tr("Cannot connect: %1").arg(q(stream.error().message)));
    return false;
  }
  m_source = new StreamSource(std::move(*stream), this);
  connect(m_source, &SampleSource::samplesArrived, this, [this](const SampleChunk& c) { onSamples(c); });
  connect(m_source, &SampleSource::error, this, [this](const QString& m) { fail(m); });
  connect(m_source, &SampleSource::stalled, this, [this](double s) { m_status->setText(tr("No data for %1 s.").arg(s, 0, 'f', 0)); });
  if (!m_source->start()) {
    fail(tr("Cannot connect: %1").arg(m_source->status()));
    m_source->deleteLater();
    m_source = nullptr;
    return false;
  }
  m_specText = specText.trimmed();
  m_spec->setEditText(m_specText);
  settings::setPageValue(kPage, QStringLiteral("source"), m_specText);
  m_stats = core::io::StreamStatistics();
  m_filter.reset();
  m_lastT.reset();
  m_pending = core::Recording();
  m_received = 0;
  m_accPlot->clear();
  m_gyrPlot->clear();
  m_status->setStyleSheet(QString());
  m_status->setText(tr("Connected to %1.").arg(q(m_source->stream().name())));
  updateButtons();
  return true;
}

void LiveMonitorPage::disconnectSource() {
  if (!m_source) return;
  m_source->stop();
  m_source->deleteLater();
  m_source = nullptr;
  if (m_pending.n() > 0) redraw();
  m_status->setText(tr("Disconnected."));
  updateButtons();
}

void LiveMonitorPage::onSamples(const core::Recording& chunk) {
  if (chunk.n() == 0) return;
  if (m_stats.samples() == 0) m_stats = core::io::StreamStatistics(chunk.rate_hz);
  m_stats.add(chunk);
  if (m_source) m_stats.addCounterDrops(m_source->stream().counterDrops() - m_stats.counterDrops());
  m_received += chunk.n();
  // The orientation follows every sample, on the device clock.
  if (!m_filter) {
    const double ts = chunk.rate_hz > 0 ? 1.0 / chunk.rate_hz : 0.01;
    auto f = core::filters::createFilter("vqf", {}, ts);
    if (f) m_filter = std::move(*f);
  }
  if (m_filter)
    for (std::size_t i = 0; i < chunk.n(); ++i) {
      const double dt = m_lastT && chunk.t_s[i] > *m_lastT ? chunk.t_s[i] - *m_lastT : m_stats.interval_s();
      m_filter->update(chunk.gyr_rad_s[i], chunk.acc_m_s2[i], dt > 0 ? dt : 0.01);
      m_lastT = chunk.t_s[i];
    }
  if (m_writer) {
    if (auto r = m_writer->appendSamples(chunk); !r)
      fail(tr("Recording: %1").arg(q(r.error().message)));
    else
      m_recorded += chunk.n();
  }
  m_pending.t_s.insert(m_pending.t_s.end(), chunk.t_s.begin(), chunk.t_s.end());
  m_pending.acc_m_s2.insert(m_pending.acc_m_s2.end(), chunk.acc_m_s2.begin(), chunk.acc_m_s2.end());
  m_pending.gyr_rad_s.insert(m_pending.gyr_rad_s.end(), chunk.gyr_rad_s.begin(), chunk.gyr_rad_s.end());
  m_dirty = true;  // drawn by the next frame, not now
}

void LiveMonitorPage::redraw() {
  m_dirty = false;
  ++m_redraws;
  if (m_pending.n() > 0) {
    m_accPlot->appendData(m_pending.t_s, m_pending.acc_m_s2, 1.0, kWindow_s);
    m_gyrPlot->appendData(m_pending.t_s, m_pending.gyr_rad_s, kDegPerRad, kWindow_s);
    m_pending = core::Recording();
  }
  if (m_filter) m_view->setOrientation(m_filter->q_ES());
  const auto w = m_stats.rateWarning();
  QString text = statisticsText();
  if (w) text += QStringLiteral("\n") + tr("Warning: %1").arg(q(w->message));
  m_statsLabel->setText(text);
  m_statsLabel->setStyleSheet(w ? QStringLiteral("QLabel { font-size:12pt; padding:4px; background:#fff3e0; color:#b71c1c; }")
                           : QStringLiteral("QLabel { font-size:12pt; padding:4px; }"));
}

QString LiveMonitorPage::statisticsText() const {
  if (m_stats.samples() == 0) return tr("No samples yet.");
  QString s = tr("%1 samples · %2").arg(m_received).arg(q(m_stats.summary()));
  if (m_stats.gaps() > 0) s += tr(" · %1 gap(s), longest %2 s").arg(m_stats.gaps()).arg(m_stats.longestGap_s(), 0, 'f', 2);
  if (m_writer) s += tr(" · recording (%1 samples)").arg(m_recorded);
  return s;
}

std::optional<core::math::Quat> LiveMonitorPage::orientation() const {
  if (!m_filter) return std::nullopt;
  return m_filter->q_ES();
}

bool LiveMonitorPage::startRecording() {
  m_lastError.clear();
  if (!m_source) {
    fail(tr("Connect a source first, then record."));
    return false;
  }
  std::error_code ec;
  std::filesystem::create_directories(m_sessionDir.toStdString(), ec);
  if (ec) {
    fail(tr("Cannot create %1: %2").arg(m_sessionDir, q(ec.message())));
    return false;
  }
  const QString path = QDir(m_sessionDir).filePath(
      QStringLiteral("monitor_%1.gimbal").arg(QDateTime::currentDateTimeUtc().toString(QStringLiteral("yyyyMMdd-HHmmss-zzz"))));
  core::session::SessionMeta meta;
  meta.protocol = "live-monitor";
  meta.rate_hz = m_stats.nominalRate_hz();
  meta.values["source_spec"] = m_specText.toStdString();
  if (!m_profilePath.isEmpty()) meta.values["device_profile"] = m_profilePath.toStdString();
  auto w = core::session::SessionWriter::create(path.toStdString(), meta);
  if (!w) {
    fail(tr("Cannot record: %1").arg(q(w.error().message)));
    return false;
  }
  m_writer = std::make_unique<core::session::SessionWriter>(std::move(*w));
  m_recorded = 0;
  m_lastPath = path;
  m_status->setStyleSheet(QString());
  m_status->setText(tr("Recording to %1.").arg(path));
  updateButtons();
  return true;
}

bool LiveMonitorPage::addMarker(const QString& text) {
  if (!m_writer) {
    fail(tr("Markers are set while recording."));
    return false;
  }
  const QString t = text.trimmed().isEmpty() ? tr("marker") : text.trimmed();
  // At the device time of the last sample recorded (0 before any).
  std::optional<double> at;
  if (m_lastT) at = *m_lastT;
  if (auto r = m_writer->addNote(t.toStdString(), at, core::session::NoteKind::kMarker); !r) {
    fail(tr("Marker not stored: %1").arg(q(r.error().message)));
    return false;
  }
  m_status->setText(tr("Marker \"%1\" at %2 s.").arg(t).arg(at.value_or(0.0), 0, 'f', 2));
  m_markerText->clear();
  return true;
}

QString LiveMonitorPage::stopRecording() {
  if (!m_writer) return {};
  // The session keeps the rate measured on the device clock and the drops.
  if (m_stats.measuredRate_hz() > 0) (void)m_writer->setValue("measured_rate_hz", gd::numberText(m_stats.measuredRate_hz()));
  (void)m_writer->setValue("dropped_samples", std::to_string(m_stats.droppedSamples()));
  if (auto w = m_stats.rateWarning()) (void)m_writer->setValue("rate_warning", w->message);
  if (auto w = m_stats.dropWarning()) (void)m_writer->setValue("drop_warning", w->message);
  if (auto r = m_writer->close(); !r) fail(tr("Recording not closed properly: %1").arg(q(r.error().message)));
  m_writer.reset();
  m_status->setText(tr("Recorded %1 samples to %2.").arg(m_recorded).arg(m_lastPath));
  updateButtons();
  return m_lastPath;
}

void LiveMonitorPage::updateButtons() {
  m_connect->setText(connected() ? tr("Disconnect") : tr("Connect"));
  m_record->setText(recording() ? tr("Stop recording") : tr("Record"));
  m_record->setEnabled(connected() || recording());
  m_marker->setEnabled(recording());
  m_markerText->setEnabled(recording());
  m_openReplay->setEnabled(!recording() && !m_lastPath.isEmpty());
}

// ---------------------------------------------------------------------------------------------

OrientationView::OrientationView(QWidget* parent) : QWidget(parent) {
  setMinimumSize(220, 220);
  setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Expanding);
}

void OrientationView::setOrientation(const core::math::Quat& q_ES) {
  m_q = q_ES.normalized();
  update();
}

void OrientationView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.setRenderHint(QPainter::Antialiasing);
  p.fillRect(rect(), QColor(0xfa, 0xfa, 0xfa));
  const double s = 0.32 * std::min(width(), height());
  const QPointF c(width() / 2.0, height() / 2.0);
  // A fixed camera: Earth's z up on screen, looking from (x, -y) a little from above.
  const auto project = [&](const Eigen::Vector3d& e) {
    const double yaw = -0.6, tilt = 0.45;
    const double x1 = std::cos(yaw) * e.x() - std::sin(yaw) * e.y();
    const double y1 = std::sin(yaw) * e.x() + std::cos(yaw) * e.y();
    const double up = std::cos(tilt) * e.z() - std::sin(tilt) * y1;
    return QPointF(c.x() + s * x1, c.y() - s * up);
  };
  // The ground grid.
  p.setPen(QPen(QColor(0xd0, 0xd0, 0xd0), 1));
  for (int i = -2; i <= 2; ++i) {
    p.drawLine(project({i * 0.5, -1.0, -0.9}), project({i * 0.5, 1.0, -0.9}));
    p.drawLine(project({-1.0, i * 0.5, -0.9}), project({1.0, i * 0.5, -0.9}));
  }
  // The sensor: a flat box 1.2 x 0.8 x 0.25 in S, rotated into E.
  const Eigen::Vector3d half(0.6, 0.4, 0.125);
  std::array<QPointF, 8> v;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d corner((i & 1 ? 1 : -1) * half.x(), (i & 2 ? 1 : -1) * half.y(), (i & 4 ? 1 : -1) * half.z());
    v[static_cast<std::size_t>(i)] = project(m_q * corner);
  }
  p.setPen(QPen(QColor(0x45, 0x5a, 0x64), 2));
  for (int i = 0; i < 8; ++i)
    for (int bit : {1, 2, 4})
      if (!(i & bit)) p.drawLine(v[static_cast<std::size_t>(i)], v[static_cast<std::size_t>(i | bit)]);
  const QColor colours[3] = {QColor(0xd3, 0x2f, 0x2f), QColor(0x38, 0x8e, 0x3c), QColor(0x19, 0x76, 0xd2)};
  const char* names[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d axis = m_q * (0.95 * Eigen::Vector3d::Unit(k));
    p.setPen(QPen(colours[k], 3));
    p.drawLine(project(Eigen::Vector3d::Zero()), project(axis));
    p.drawText(project(axis * 1.08), QString::fromLatin1(names[k]));
  }
  p.setPen(QColor(0x60, 0x60, 0x60));
  p.drawText(rect().adjusted(6, 6, -6, -6), Qt::AlignLeft | Qt::AlignTop, tr("Earth z up"));
}

}  // namespace gimballab::ui
