/// \file gimbal_model_page.cpp
/// The Gimbal page (gimbal_model_page.hpp).
#include "ui/gimbal_model_page.hpp"
#include "ui/theme.hpp"
#include "ui/app_settings.hpp"

#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QPushButton>
#include <QSpinBox>
#include <QSplitter>
#include <QTableWidget>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>

#include "core/atomic_file.hpp"
#include "core/evaluation/gimbal_calibration.hpp"
#include "core/io/recording_loader.hpp"
#include "core/json_text.hpp"
#include "core/protocols/protocol_simulator.hpp"
#include "core/result_table.hpp"
#include "widgets/gimbal_view_3d.hpp"

namespace gimballab::ui {

namespace gm = core::gimbal;
namespace ev = core::evaluation;

namespace {

constexpr const char* kProtocol = "gimbal-identify";
// Dials at which the model is drawn: every joint away from its zero so each tilt shows.
const gm::DialAngles kShowDials{30.0, 54.0, 90.0};

QString label(const std::string& key) {
  static const std::map<std::string, QString> names = {
      {"bearing_tilt_x_deg", QObject::tr("Bearing axis tilt about X")},
      {"bearing_tilt_y_deg", QObject::tr("Bearing axis tilt about Y")},
      {"outer_tilt_x_deg", QObject::tr("Outer axis tilt about X")},
      {"outer_tilt_z_deg", QObject::tr("Outer axis tilt about Z")},
      {"inner_tilt_x_deg", QObject::tr("Inner axis tilt about X")},
      {"inner_tilt_y_deg", QObject::tr("Inner axis tilt about Y")},
      {"bearing_zero_deg", QObject::tr("Bearing dial zero")},
      {"outer_zero_deg", QObject::tr("Outer dial zero")},
      {"inner_zero_deg", QObject::tr("Inner dial zero")},
      {"bearing_wobble_deg", QObject::tr("Bearing wobble")},
      {"bearing_wobble_phase_deg", QObject::tr("Bearing wobble phase")},
      {"mount_roll_deg", QObject::tr("Sensor mount roll")},
      {"mount_pitch_deg", QObject::tr("Sensor mount pitch")},
      {"mount_yaw_deg", QObject::tr("Sensor mount yaw")}};
  auto it = names.find(key);
  return it != names.end() ? it->second : QString::fromStdString(key);
}

// Why a parameter cannot be told apart from the others (docs/ALGORITHMS.md).
QString reason(const std::string& key) {
  if (key == "bearing_zero_deg") return QObject::tr("a turn of the whole gimbal about the vertical (heading)");
  if (key == "outer_tilt_z_deg") return QObject::tr("the yoke turned about the vertical: heading and mount yaw");
  if (key == "inner_zero_deg") return QObject::tr("the same as a turn of the sensor on its plate (mount yaw)");
  if (key == "outer_zero_deg") return QObject::tr("tilts the inner frame: inner axis tilt about Y and mount pitch");
  if (key == "bearing_wobble_deg" || key == "bearing_wobble_phase_deg")
    return QObject::tr("a fixed tilt of the whole chain, taken up by the axis tilts and the mount");
  return QObject::tr("not excited by these recordings");
}

double valueOf(const gm::GimbalErrors& e, const std::string& key) { return e.toJson().at(key).get<double>(); }

QTableWidgetItem* cell(const QString& text, bool number, bool dim = false) {
  auto* it = new QTableWidgetItem(text);
  it->setFlags(it->flags() & ~Qt::ItemIsEditable);
  if (number) it->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
  if (dim) it->setForeground(QColor(130, 130, 130));
  return it;
}

QString fixed(double v, int decimals = 4) { return QString::fromStdString(core::formatFixed(v, decimals)); }

}  // namespace

GimbalModelPage::GimbalModelPage(QWidget* parent) : QWidget(parent) {
  m_open = new QPushButton(tr("Open recordings…"), this);
  m_open->setToolTip(tr("Recordings of the %1 protocol (calibrated, or choose the sensor's calibration)").arg(QLatin1String(kProtocol)));
  m_cal = new QPushButton(tr("Sensor calibration…"), this);
  m_sim = new QPushButton(tr("Simulate a session"), this);
  m_sim->setToolTip(tr("A session on a gimbal with typical construction errors and a calibrated typical sensor"));
  m_seed = new QSpinBox(this);
  m_seed->setRange(1, 100000);
  m_seed->setValue(1);
  m_seed->setPrefix(tr("seed "));
  m_estimate = new QPushButton(tr("Estimate"), this);
  m_estimate->setEnabled(false);
  m_save = new QPushButton(tr("Save GIMBAL.json…"), this);
  m_save->setEnabled(false);
  m_exaggeration = new QDoubleSpinBox(this);
  m_exaggeration->setRange(1.0, 100.0);
  m_exaggeration->setDecimals(0);
  m_exaggeration->setValue(20.0);
  m_exaggeration->setPrefix(tr("errors drawn ×"));

  auto* buttons = new QHBoxLayout;
  for (QWidget* w : std::initializer_list<QWidget*>{m_open, m_cal, m_sim, m_seed, m_estimate, m_save}) buttons->addWidget(w);
  buttons->addStretch(1);
  buttons->addWidget(m_exaggeration);

  m_status = new QLabel(tr("Open recordings of the %1 protocol or simulate a session.").arg(QLatin1String(kProtocol)), this);
  m_status->setWordWrap(true);
  m_table = new QTableWidget(0, 5, this);
  m_table->setHorizontalHeaderLabels({tr("Parameter"), tr("Estimate (°)"), tr("Std (°)"), tr("Simulated (°)"), tr("Equivalent truth (°)")});
  m_table->horizontalHeader()->setSectionResizeMode(0, QHeaderView::Stretch);
  for (int c = 1; c < 5; ++c) m_table->horizontalHeader()->setSectionResizeMode(c, QHeaderView::ResizeToContents);
  m_table->verticalHeader()->hide();
  m_table->setColumnHidden(3, true);
  m_table->setColumnHidden(4, true);
  m_notes = new QLabel(this);
  m_notes->setWordWrap(true);
  m_notes->setTextFormat(Qt::RichText);
  m_notes->setAlignment(Qt::AlignTop | Qt::AlignLeft);

  auto* left = new QWidget(this);
  auto* leftLayout = new QVBoxLayout(left);
  leftLayout->setContentsMargins(0, 0, 0, 0);
  leftLayout->addWidget(m_table, 3);
  leftLayout->addWidget(m_notes, 2);

  m_view = new widgets::GimbalView3D(this);
  m_view->setMinimumSize(420, 420);
  m_view->setShowJointAxes(true);
  m_view->setDials(kShowDials);
  m_view->aimCameraAtSensor();  // the sensor on its platform is seen, not the platform's back

  m_drawn = new QLabel(this);
  m_drawn->setWordWrap(true);
  auto* right = new QWidget(this);
  auto* rightLayout = new QVBoxLayout(right);
  rightLayout->setContentsMargins(0, 0, 0, 0);
  rightLayout->addWidget(m_view, 1);
  rightLayout->addWidget(m_drawn);

  auto* split = new QSplitter(Qt::Horizontal, this);
  split->addWidget(left);
  split->addWidget(right);
  split->setStretchFactor(0, 3);
  split->setStretchFactor(1, 2);

  auto* layout = new QVBoxLayout(this);
  layout->addLayout(buttons);
  layout->addWidget(m_status);
  layout->addWidget(split, 1);

  connect(m_open, &QPushButton::clicked, this, [this] {
    const QStringList files = settings::openFileNames(this, QStringLiteral("gimbal-model-page-recordings-of"), tr("Recordings of %1").arg(QLatin1String(kProtocol)), {});
    if (!files.isEmpty() && openRecordings(files)) estimate();
  });
  connect(m_cal, &QPushButton::clicked, this, [this] {
    const QString f = settings::openFileName(this, QStringLiteral("gimbal-model-page-sensor-calibration"), tr("Sensor calibration"), tr("Calibration (*.json)"));
    if (!f.isEmpty()) setCalibrationFile(f);
  });
  connect(m_sim, &QPushButton::clicked, this, [this] {
    simulate(static_cast<unsigned>(m_seed->value()));
    estimate();
  });
  connect(m_estimate, &QPushButton::clicked, this, [this] { estimate(); });
  connect(m_save, &QPushButton::clicked, this, [this] {
    const QString f = settings::saveFileName(this, QStringLiteral("gimbal-model-page-save-the-gimbal-model"), tr("Save the gimbal model"), tr("Gimbal model (*.json)"), QStringLiteral("GIMBAL.json"));
    if (!f.isEmpty()) save(f);
  });
  connect(m_exaggeration, &QDoubleSpinBox::valueChanged, this, [this] { updateView(); });
  updateView();
}

void GimbalModelPage::setStatus(const QString& text, bool error) {
  m_status->setText(text);
  m_status->setStyleSheet(
      error ? QStringLiteral("color: %1;").arg(Theme::instance()->statusColour(Theme::Status::Error).name()) : QString());
  if (error) m_error = text;
}

bool GimbalModelPage::setCalibrationFile(const QString& path) {
  auto c = core::calibration::readCalibrationFile(path.toStdString());
  if (!c) {
    setStatus(QString::fromStdString(c.error().message), true);
    return false;
  }
  m_calibration = c->info;
  setStatus(tr("Sensor calibration %1: applied to recordings opened from now on.").arg(QFileInfo(path).fileName()));
  return true;
}

bool GimbalModelPage::openRecordings(const QStringList& files) {
  std::vector<core::Recording> recs;
  for (const QString& f : files) {
    auto rec = core::io::loadRecording(f.toStdString());
    if (!rec) {
      setStatus(QString::fromStdString(rec.error().message), true);
      return false;
    }
    if (m_calibration) {
      auto c = core::calibration::applyCalibration(*rec, *m_calibration);
      if (!c) {
        setStatus(f + QStringLiteral(": ") + QString::fromStdString(c.error().message), true);
        return false;
      }
      rec = std::move(*c);
    }
    rec->source_path = QFileInfo(f).fileName().toStdString();
    recs.push_back(std::move(*rec));
  }
  m_recordings = std::move(recs);
  m_truth.reset();
  m_truthEquivalent.reset();
  m_result.reset();
  m_estimate->setEnabled(!m_recordings.empty());
  m_save->setEnabled(false);
  setStatus(tr("%n recording(s) loaded.", nullptr, static_cast<int>(m_recordings.size())));
  fillTable();
  updateView();
  return true;
}

void GimbalModelPage::simulate(unsigned seed) {
  auto p = core::protocols::findProtocol(kProtocol);
  if (!p) {
    setStatus(QString::fromStdString(p.error().message), true);
    return;
  }
  gm::SimulationParams sp;
  sp.seed = seed;
  sp.gimbal = gm::GimbalErrors::typical(seed);
  sp.imu = gm::ImuErrors::typical(seed);
  sp.sensor_id = "sim" + std::to_string(seed);
  core::Recording rec = core::protocols::simulateProtocol(*p, sp).recording;
  // The sensor's exact calibration: what a good Ferraris calibration leaves (noise, quantisation).
  core::calibration::CalibrationInfo c;
  c.from_acc_unit = "m/s^2";
  c.from_gyr_unit = "deg/s";
  c.K_a = sp.imu.K_a;
  c.R_a = sp.imu.R_a;
  c.b_a = sp.imu.b_a;
  c.K_g = sp.imu.K_g;
  c.R_g = sp.imu.R_g;
  c.K_ga = sp.imu.K_ga;
  c.b_g = sp.imu.b_g;
  if (auto cal = core::calibration::applyCalibration(rec, c)) rec = std::move(*cal);
  rec.source_path = "simulated (seed " + std::to_string(seed) + ")";
  m_recordings = {rec};
  m_seed->setValue(static_cast<int>(seed));
  m_truth = sp.gimbal;
  m_truthEquivalent.reset();
  if (auto layout = ev::gimbalObservations(rec, *p, rec.source_path))
    if (auto eq = gm::identifyGimbal(gm::predictObservations(sp.gimbal, *layout))) m_truthEquivalent = eq->errors;
  m_result.reset();
  m_estimate->setEnabled(true);
  m_save->setEnabled(false);
  setStatus(tr("Simulated a %1 session (seed %2): typical gimbal errors, typical sensor with its exact calibration applied.")
                .arg(QLatin1String(kProtocol))
                .arg(seed));
  fillTable();
  updateView();
}

bool GimbalModelPage::estimate() {
  m_error.clear();
  auto p = core::protocols::findProtocol(kProtocol);
  if (!p) {
    setStatus(QString::fromStdString(p.error().message), true);
    return false;
  }
  auto r = ev::identifyGimbalFromRecordings(m_recordings, *p);
  if (!r) {
    setStatus(QString::fromStdString(r.error().message), true);
    m_result.reset();
    fillTable();
    updateView();
    return false;
  }
  m_result = *r;
  m_save->setEnabled(true);
  setStatus(tr("%1 holds and %2 turns from %n recording(s); fit residual %3° (gravity), %4° (axes); σ0 %5.",
               nullptr, static_cast<int>(m_recordings.size()))
                .arg(r->n_gravity)
                .arg(r->n_axes)
                .arg(fixed(r->rms_gravity_deg))
                .arg(fixed(r->rms_axes_deg))
                .arg(fixed(r->sigma0, 2)));
  fillTable();
  updateView();
  return true;
}

bool GimbalModelPage::save(const QString& path) {
  if (!m_result) {
    setStatus(tr("Nothing to save: estimate first."), true);
    return false;
  }
  if (auto w = core::writeFileAtomic(path.toStdString(), core::jsonText(m_result->toJson(), 2) + "\n"); !w) {
    setStatus(QString::fromStdString(w.error().message), true);
    return false;
  }
  setStatus(tr("Wrote %1 (use it with evaluate --gimbal).").arg(path));
  return true;
}

void GimbalModelPage::setExaggeration(double factor) { m_exaggeration->setValue(factor); }

void GimbalModelPage::fillTable() {
  const auto& keys = gm::gimbalErrorKeys();
  m_table->setRowCount(static_cast<int>(keys.size()));
  m_table->setColumnHidden(3, !m_truth);
  m_table->setColumnHidden(4, !m_truthEquivalent);
  for (int r = 0; r < static_cast<int>(keys.size()); ++r) {
    const std::string& key = keys[static_cast<std::size_t>(r)];
    const bool fixedAtZero = m_result && std::find(m_result->not_identifiable.begin(), m_result->not_identifiable.end(), key) !=
                                             m_result->not_identifiable.end();
    m_table->setItem(r, 0, cell(label(key), false, fixedAtZero));
    if (m_result) {
      m_table->setItem(r, 1, cell(fixedAtZero ? tr("0 (held)") : fixed(valueOf(m_result->errors, key)), true, fixedAtZero));
      const auto it = m_result->std_deg.find(key);
      m_table->setItem(r, 2, cell(fixedAtZero ? tr("not identifiable")
                                              : (it != m_result->std_deg.end() && std::isfinite(it->second) ? fixed(it->second) : QStringLiteral("–")),
                                  true, fixedAtZero));
    } else {
      m_table->setItem(r, 1, cell(QString(), true));
      m_table->setItem(r, 2, cell(QString(), true));
    }
    m_table->setItem(r, 3, cell(m_truth ? fixed(valueOf(*m_truth, key)) : QString(), true));
    m_table->setItem(r, 4, cell(m_truthEquivalent ? fixed(valueOf(*m_truthEquivalent, key)) : QString(), true, fixedAtZero));
  }
  QString notes;
  if (m_result && !m_result->not_identifiable.empty()) {
    notes = tr("<b>Not identifiable</b> (held at 0; the estimated parameters take up their effect, so the "
               "reference orientations are those of the real gimbal):<ul>");
    for (const auto& key : m_result->not_identifiable)
      notes += QStringLiteral("<li>%1: %2</li>").arg(label(key), reason(key));
    notes += QStringLiteral("</ul>");
    if (m_truthEquivalent)
      notes += tr("<i>Equivalent truth</i>: the simulated gimbal written with the same parameters held at 0.");
  }
  m_notes->setText(notes);
}

void GimbalModelPage::updateView() {
  gm::GimbalErrors shown;
  if (m_result) {
    // Every error enlarged by the same factor (the wobble phase kept), at most so far that the
    // largest stays a small error (10 deg), so the tilts and offsets can be seen.
    const gm::GimbalErrors& e = m_result->errors;
    double* const fields[] = {&shown.bearing_tilt_x_deg, &shown.bearing_tilt_y_deg, &shown.outer_tilt_x_deg,
                              &shown.outer_tilt_z_deg,   &shown.inner_tilt_x_deg,   &shown.inner_tilt_y_deg,
                              &shown.bearing_zero_deg,   &shown.outer_zero_deg,     &shown.inner_zero_deg,
                              &shown.bearing_wobble_deg, &shown.mount_roll_deg,     &shown.mount_pitch_deg,
                              &shown.mount_yaw_deg};
    shown = e;
    double largest = 0.0;
    for (double* f : fields) largest = std::max(largest, std::abs(*f));
    const double k = largest > 0.0 ? std::min(m_exaggeration->value(), 9.9 / largest) : m_exaggeration->value();
    for (double* f : fields) *f *= k;
    m_drawn->setText(tr("Drawn at bearing %1°, outer %2°, inner %3° with every estimated error ×%4%5; the "
                        "translucent sensor is where the ideal gimbal would hold it.")
                         .arg(kShowDials.bearing_deg)
                         .arg(kShowDials.outer_deg)
                         .arg(kShowDials.inner_deg)
                         .arg(fixed(k, 1))
                         .arg(k < m_exaggeration->value() ? tr(" (the largest at 10°)") : QString()));
  } else {
    m_drawn->setText(tr("The ideal gimbal; the estimate is drawn here with its errors enlarged."));
  }
  m_view->setModel(gm::GimbalModel(shown));
  m_view->setDials(kShowDials);
  m_view->setGhost(m_result ? std::optional<core::math::Quat>(gm::GimbalModel::idealQ_ES(kShowDials)) : std::nullopt);
}

}  // namespace gimballab::ui
