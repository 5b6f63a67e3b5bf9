#include "ui/replay_filter_panel.hpp"

#include <QCheckBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QListWidget>
#include <QPainter>
#include <QPixmap>
#include <QScrollArea>
#include <QSlider>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <iterator>

#include "ui/theme.hpp"
#include "core/filters/filter_registry.hpp"

namespace gimballab::ui {

namespace {
constexpr int kNameRole = Qt::UserRole + 1;
constexpr int kSliderSteps = 1000;

QIcon swatch(const QColor& c) {
  QPixmap pix(14, 14);
  pix.fill(Qt::transparent);
  QPainter p(&pix);
  p.setRenderHint(QPainter::Antialiasing);
  p.setBrush(c);
  p.setPen(c.darker(140));
  p.drawRoundedRect(QRectF(1, 1, 12, 12), 3, 3);
  return QIcon(pix);
}

/// Slider scale of a parameter: logarithmic from default / 20 to default * 20 for a positive
/// default, linear 0 .. 1 otherwise.
struct SliderScale {
  double lo, hi;
  bool log;
  int toSlider(double v) const {
    const double f =
        log ? (std::log(std::max(v, lo)) - std::log(lo)) / (std::log(hi) - std::log(lo))
            : (v - lo) / (hi - lo);
    return static_cast<int>(std::lround(std::clamp(f, 0.0, 1.0) * kSliderSteps));
  }
  double fromSlider(int s) const {
    const double f = static_cast<double>(s) / kSliderSteps;
    return log ? std::exp(std::log(lo) + f * (std::log(hi) - std::log(lo))) : lo + f * (hi - lo);
  }
};
SliderScale scaleFor(const core::filters::FilterParamInfo& p) {
  // The registry's range of sensible values where it gives one.
  const bool lo = std::isfinite(p.min_value), hi = std::isfinite(p.max_value);
  if (lo && hi && p.max_value > p.min_value) {
    if (p.min_value > 0 && p.max_value / p.min_value >= 20.0)
      return {p.min_value, p.max_value, true};
    return {p.min_value, p.max_value, false};
  }
  if (p.default_value > 0) return {p.default_value / 20.0, p.default_value * 20.0, true};
  return {0.0, 1.0, false};
}
}  // namespace

QColor ReplayFilterPanel::colour(const std::string& filter) {
  // Colours that stay apart from the sensor axes' red, green and blue.
  static const QColor palette[] = {QColor(230, 120, 20), QColor(140, 60, 170), QColor(0, 150, 150),
                                   QColor(200, 50, 130), QColor(120, 90, 40),  QColor(90, 110, 20),
                                   QColor(60, 60, 60),   QColor(30, 120, 210)};
  const auto names = core::replay::offeredFilters();
  const auto it = std::find(names.begin(), names.end(), filter);
  const auto i = static_cast<std::size_t>(it - names.begin());
  return palette[i % std::size(palette)];
}

ReplayFilterPanel::ReplayFilterPanel(QWidget* parent) : QWidget(parent) {
  m_list = new QListWidget(this);
  m_list->setSelectionMode(QAbstractItemView::SingleSelection);
  for (const std::string& name : core::replay::offeredFilters()) {
    const auto* info = core::filters::findFilter(name);
    QString label = QString::fromStdString(name);
    if (info && !info->streaming) label += tr("  (offline)");
    auto* item = new QListWidgetItem(swatch(colour(name)), label, m_list);
    item->setData(kNameRole, QString::fromStdString(name));
    item->setFlags(item->flags() | Qt::ItemIsUserCheckable);
    item->setCheckState(Qt::Unchecked);
    if (info) item->setToolTip(QString::fromStdString(info->description));
    std::map<std::string, double>& params = m_params[name];
    if (info)
      for (const auto& p : info->params) params[p.name] = p.default_value;
  }
  // Every filter in view without scrolling.
  m_list->setFixedHeight(std::max(18, m_list->sizeHintForRow(0)) * m_list->count() +
                         2 * m_list->frameWidth() + 4);
  connect(m_list, &QListWidget::itemChanged, this, [this] {
    if (!m_updating) emit changed();
  });
  connect(m_list, &QListWidget::currentItemChanged, this, [this](QListWidgetItem* item) {
    if (item) showParams(item->data(kNameRole).toString().toStdString());
  });
  m_paramBox = new QGroupBox(tr("Parameters"), this);
  auto* pl = new QVBoxLayout(m_paramBox);
  m_description = new QLabel(this);
  m_description->setWordWrap(true);
  Theme::instance()->setMuted(m_description);
  pl->addWidget(m_description);
  m_form = new QFormLayout;
  m_form->setFieldGrowthPolicy(QFormLayout::AllNonFixedFieldsGrow);
  pl->addLayout(m_form);
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->addWidget(m_list);
  // A filter with many parameters (VQF) scrolls instead of squeezing the rest of the tab.
  auto* scroll = new QScrollArea(this);
  scroll->setWidget(m_paramBox);
  scroll->setWidgetResizable(true);
  scroll->setFrameShape(QFrame::NoFrame);
  scroll->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);  // the rows fit the width instead
  layout->addWidget(scroll, 1);
  if (m_list->count() > 0) m_list->setCurrentRow(0);
}

std::vector<core::replay::FilterChoice> ReplayFilterPanel::choices() const {
  std::vector<core::replay::FilterChoice> out;
  for (int i = 0; i < m_list->count(); ++i) {
    const QListWidgetItem* item = m_list->item(i);
    if (item->checkState() != Qt::Checked) continue;
    const std::string name = item->data(kNameRole).toString().toStdString();
    out.push_back({name, m_params.at(name)});
  }
  return out;
}

void ReplayFilterPanel::setChoices(const std::vector<core::replay::FilterChoice>& choices) {
  m_updating = true;
  for (int i = 0; i < m_list->count(); ++i) {
    QListWidgetItem* item = m_list->item(i);
    const std::string name = item->data(kNameRole).toString().toStdString();
    const auto it =
        std::find_if(choices.begin(), choices.end(), [&](const auto& c) { return c.name == name; });
    item->setCheckState(it == choices.end() ? Qt::Unchecked : Qt::Checked);
    if (it != choices.end())
      for (const auto& [k, v] : it->params) m_params[name][k] = v;
  }
  m_updating = false;
  showParams(m_shown);
  emit changed();
}

void ReplayFilterPanel::setParam(const std::string& filter, const std::string& param,
                                 double value) {
  m_params[filter][param] = value;
  if (filter == m_shown) showParams(filter);
  emit changed();
}

void ReplayFilterPanel::showParams(const std::string& filter) {
  m_shown = filter;
  while (m_form->rowCount() > 0) m_form->removeRow(0);
  const auto* info = core::filters::findFilter(filter);
  if (!info) return;
  m_paramBox->setTitle(tr("Parameters of %1").arg(QString::fromStdString(filter)));
  m_description->setText(QString::fromStdString(info->description));
  if (info->params.empty()) m_form->addRow(new QLabel(tr("none"), this));
  for (const auto& p : info->params) {
    const std::string pname = p.name;
    const double value = m_params[filter].count(pname) ? m_params[filter][pname] : p.default_value;
    auto* label = new QLabel(QString::fromStdString(pname), this);
    label->setToolTip(QString::fromStdString(p.description));
    if (p.unit == "bool") {
      auto* box = new QCheckBox(this);
      box->setChecked(value != 0.0);
      box->setToolTip(QString::fromStdString(p.description));
      connect(box, &QCheckBox::toggled, this, [this, filter, pname](bool on) {
        m_params[filter][pname] = on ? 1.0 : 0.0;
        emit changed();
      });
      m_form->addRow(label, box);
      continue;
    }
    auto* row = new QWidget(this);
    auto* hl = new QHBoxLayout(row);
    hl->setContentsMargins(0, 0, 0, 0);
    auto* spin = new QDoubleSpinBox(row);
    spin->setDecimals(5);
    spin->setRange(std::isfinite(p.min_value) ? p.min_value : 0.0,
                   std::isfinite(p.max_value) ? p.max_value : 1e6);
    spin->setSingleStep(p.default_value > 0 ? p.default_value / 10.0 : 0.01);
    spin->setValue(value);
    spin->setSuffix(p.unit.empty() ? QString()
                                   : QStringLiteral(" ") + QString::fromStdString(p.unit));
    spin->setToolTip(QString::fromStdString(p.description));
    spin->setKeyboardTracking(false);
    spin->setMinimumWidth(130);
    auto* slider = new QSlider(Qt::Horizontal, row);
    slider->setMinimumWidth(70);
    slider->setRange(0, kSliderSteps);
    const SliderScale sc = scaleFor(p);
    slider->setValue(sc.toSlider(value));
    slider->setToolTip(
        (sc.log ? tr("logarithmic, %1 to %2") : tr("%1 to %2")).arg(sc.lo).arg(sc.hi));
    hl->addWidget(spin);
    hl->addWidget(slider, 1);
    connect(slider, &QSlider::valueChanged, spin,
            [spin, sc](int s) { spin->setValue(sc.fromSlider(s)); });
    connect(spin, &QDoubleSpinBox::valueChanged, this, [this, filter, pname, slider, sc](double v) {
      {
        const QSignalBlocker block(slider);
        slider->setValue(sc.toSlider(v));
      }
      if (m_params[filter][pname] == v) return;
      m_params[filter][pname] = v;
      emit changed();
    });
    m_form->addRow(label, row);
  }
}

}  // namespace gimballab::ui
