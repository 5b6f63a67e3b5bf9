#include "ui/calibration_history_table.hpp"

#include <QDateTime>
#include <QFontDatabase>
#include <QHeaderView>
#include <QTimeZone>
#include <functional>
#include <optional>
#include <vector>

#include "core/calibration/calibration_quality.hpp"
#include "core/calibration/calibration_store.hpp"
#include "ui/calibration_display.hpp"

namespace gimballab::ui {

namespace cal = core::calibration;
using cal::Grade;

namespace {

// Change against the previous calibration: a misalignment column that moved by more than 1 deg
// (fail: 3 deg), or a scale that changed by more than 0.5 % (fail: 2 %), deserves a look.
constexpr double kColumnMovedWarn_deg = 1.0;
constexpr double kColumnMovedFail_deg = 3.0;
constexpr double kScaleChangedWarn_pct = 0.5;
constexpr double kScaleChangedFail_pct = 2.0;

const QColor kSpreadBackground(238, 241, 245);

}  // namespace

CalibrationHistoryTable::CalibrationHistoryTable(QWidget* parent) : QTableWidget(0, 0, parent) {
  verticalHeader()->hide();
  verticalHeader()->setDefaultSectionSize(fontMetrics().height() + 6);
  setToolTip(
      tr("The sensor's stored calibrations, oldest first (times in UTC); changes against the "
         "previous one"));
  setEditTriggers(QAbstractItemView::NoEditTriggers);
  horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  setAlternatingRowColors(true);
  setWordWrap(false);
}

QStringList CalibrationHistoryTable::showSensor(const QString& storeRoot, const QString& sensorId,
                                                const QString& highlightPath) {
  clear();
  setRowCount(0);
  setColumnCount(0);
  if (sensorId.isEmpty() || storeRoot.isEmpty()) return {};
  const cal::CalibrationStore store(storeRoot.toStdString());
  std::vector<std::string> skipped;
  auto list = store.list(sensorId.toStdString(), std::nullopt, &skipped);
  QStringList problems;
  if (!list.has_value() || list->empty()) return problems;
  std::vector<cal::CalibrationInfo> infos;
  std::vector<const cal::StoredCalibration*> entries;
  for (const auto& s : *list) {
    auto r = cal::readCalibrationFile(s.path);
    if (!r.has_value()) {
      skipped.push_back(s.path + ": " + r.error().message);
      continue;
    }
    infos.push_back(r->info);
    entries.push_back(&s);
  }
  for (const auto& s : skipped) problems << QString::fromStdString(s);
  if (infos.empty()) return problems;

  // One column per calibration (oldest first) and, for two or more, the spread: reads as
  // "how did this sensor change over time".
  const auto n = static_cast<int>(infos.size());
  std::optional<cal::CalibrationRepeatability> rep;
  if (n >= 2)
    if (auto r = cal::calibrationRepeatability(infos); r.has_value()) rep = *r;
  const int cols = 2 + n + (rep ? 1 : 0);
  setColumnCount(cols);
  QStringList headers{tr("Quantity"), tr("Unit")};
  for (int i = 0; i < n; ++i)
    headers << QDateTime::fromSecsSinceEpoch(
                   entries[static_cast<std::size_t>(i)]->time.time_since_epoch().count(),
                   QTimeZone::utc())
                   .toString(QStringLiteral("yyyy-MM-dd HH:mm"));
  if (rep) headers << tr("STD over %1").arg(rep->n);
  setHorizontalHeaderLabels(headers);
  for (int i = 0; i < n; ++i)
    horizontalHeaderItem(2 + i)->setToolTip(
        QString::fromStdString(entries[static_cast<std::size_t>(i)]->path));

  std::vector<std::optional<cal::CalibrationChange>> changes(infos.size());
  std::vector<QString> changeErrors(infos.size());
  for (std::size_t i = 1; i < infos.size(); ++i) {
    auto ch = cal::compareCalibrations(infos[i], infos[i - 1]);
    if (ch.has_value())
      changes[i] = *ch;
    else
      changeErrors[i] = QString::fromStdString(ch.error().message);
  }
  const QFont mono = QFontDatabase::systemFont(QFontDatabase::FixedFont);
  const QString ua = unitText(infos.front().from_acc_unit.value_or("?"));
  const QString ug = unitText(infos.front().from_gyr_unit.value_or("?"));
  auto addRow = [&](const QString& name, const QString& unit,
                    const std::function<QString(std::size_t)>& value,
                    const std::function<std::optional<Grade>(std::size_t)>& grade,
                    const QString& spread) {
    const int row = rowCount();
    insertRow(row);
    setItem(row, 0, new QTableWidgetItem(name));
    setItem(row, 1, new QTableWidgetItem(unit));
    for (std::size_t i = 0; i < infos.size(); ++i) {
      auto* it = new QTableWidgetItem(value(i));
      it->setFont(mono);
      it->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
      if (!highlightPath.isEmpty() && QString::fromStdString(entries[i]->path) == highlightPath) {
        QFont f = mono;
        f.setBold(true);
        it->setFont(f);
      }
      if (!changeErrors[i].isEmpty()) it->setToolTip(changeErrors[i]);
      if (auto g = grade(i)) {
        const GradeStyle gs = gradeStyle(*g);
        it->setBackground(gs.bg);
        it->setForeground(gs.fg);
      }
      setItem(row, 2 + static_cast<int>(i), it);
    }
    if (rep) {
      auto* it = new QTableWidgetItem(spread);
      QFont f = mono;
      f.setItalic(true);
      it->setFont(f);
      it->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
      it->setBackground(kSpreadBackground);
      setItem(row, cols - 1, it);
    }
  };
  auto none = [](std::size_t) { return std::optional<Grade>{}; };
  addRow(
      tr("Type"), QString(),
      [&](std::size_t i) {
        return QString::fromStdString(std::string(cal::calTypeName(infos[i].cal_type)));
      },
      none, QString());
  addRow(
      tr("Raw units"), QString(),
      [&](std::size_t i) {
        return QStringLiteral("%1, %2").arg(unitText(infos[i].from_acc_unit.value_or("?")),
                                            unitText(infos[i].from_gyr_unit.value_or("?")));
      },
      none, QString());
  const char* axes[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k)
    addRow(
        tr("K_a %1").arg(QLatin1String(axes[k])), tr("%1 per m/s²").arg(ua),
        [&](std::size_t i) { return fixedText(infos[i].K_a(k, k), 4); }, none,
        rep ? fixedText(rep->K_a_std(k, k), 4) : QString());
  for (int k = 0; k < 3; ++k)
    addRow(
        tr("b_a %1").arg(QLatin1String(axes[k])), ua,
        [&](std::size_t i) { return fixedText(infos[i].b_a(k), 3); }, none,
        rep ? fixedText(rep->b_a_std(k), 3) : QString());
  for (int k = 0; k < 3; ++k)
    addRow(
        tr("K_g %1").arg(QLatin1String(axes[k])), tr("%1 per °/s").arg(ug),
        [&](std::size_t i) { return fixedText(infos[i].K_g(k, k), 4); }, none,
        rep ? fixedText(rep->K_g_std(k, k), 4) : QString());
  for (int k = 0; k < 3; ++k)
    addRow(
        tr("b_g %1").arg(QLatin1String(axes[k])), ug,
        [&](std::size_t i) { return fixedText(infos[i].b_g(k), 3); }, none,
        rep ? fixedText(rep->b_g_std(k), 3) : QString());
  auto changeRow = [&](const QString& name, const QString& unit,
                       const std::function<double(const cal::CalibrationChange&)>& f, double warn,
                       double fail) {
    addRow(
        name, unit,
        [&](std::size_t i) {
          if (i == 0) return tr("first");
          return changes[i] ? fixedText(f(*changes[i]), 3) : tr("not comparable");
        },
        [&](std::size_t i) {
          return changes[i] ? std::optional<Grade>(cal::gradeValue(f(*changes[i]), warn, fail))
                            : std::nullopt;
        },
        QString());
  };
  changeRow(
      tr("R_a columns moved"), tr("° (max)"),
      [](const cal::CalibrationChange& c) { return c.R_a_column_angle_deg.maxCoeff(); },
      kColumnMovedWarn_deg, kColumnMovedFail_deg);
  changeRow(
      tr("R_g columns moved"), tr("° (max)"),
      [](const cal::CalibrationChange& c) { return c.R_g_column_angle_deg.maxCoeff(); },
      kColumnMovedWarn_deg, kColumnMovedFail_deg);
  changeRow(
      tr("K_a changed"), tr("% (max)"),
      [](const cal::CalibrationChange& c) { return 100.0 * c.K_a_relative.cwiseAbs().maxCoeff(); },
      kScaleChangedWarn_pct, kScaleChangedFail_pct);
  changeRow(
      tr("K_g changed"), tr("% (max)"),
      [](const cal::CalibrationChange& c) { return 100.0 * c.K_g_relative.cwiseAbs().maxCoeff(); },
      kScaleChangedWarn_pct, kScaleChangedFail_pct);
  resizeColumnsToContents();
  return problems;
}

}  // namespace gimballab::ui
