#include "ui/calibration_section_table.hpp"

#include <QHeaderView>

#include "ui/calibration_display.hpp"
#include "ui/calibration_results_view.hpp"

namespace gimballab::ui {

namespace cal = core::calibration;
using cal::Grade;

namespace {

const char* kSectionText[9] = {"+X up", "−X up",        "+Y up",        "−Y up",       "+Z up",
                               "−Z up", "turn about X", "turn about Y", "turn about Z"};

enum Column {
  kColLabel,
  kColWhat,
  kColStart,
  kColEnd,
  kColLength,
  kColStatus,
  kColQuality,
  kColCount
};

}  // namespace

CalibrationSectionTable::CalibrationSectionTable(QWidget* parent)
    : QTableWidget(9, kColCount, parent) {
  setHorizontalHeaderLabels({tr("Section"), tr("Position"), tr("Start (s)"), tr("End (s)"),
                             tr("Length (s)"), tr("Status"), tr("Quality")});
  verticalHeader()->hide();
  verticalHeader()->setDefaultSectionSize(fontMetrics().height() + 8);
  setSelectionBehavior(QAbstractItemView::SelectRows);
  setSelectionMode(QAbstractItemView::SingleSelection);
  setEditTriggers(QAbstractItemView::DoubleClicked | QAbstractItemView::EditKeyPressed);
  horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  horizontalHeader()->setStretchLastSection(true);
  setWordWrap(false);
  setToolTip(
      tr("N / Page Down: next section · P / Page Up: previous · Enter: accept and go on · "
         "double-click Start / End to type a time · drag band edges on the plots"));
  connect(this, &QTableWidget::itemChanged, this, [this](QTableWidgetItem* it) {
    if (m_filling || (it->column() != kColStart && it->column() != kColEnd)) return;
    bool ok = false;
    const double t = it->text().trimmed().replace(QLatin1Char(','), QLatin1Char('.')).toDouble(&ok);
    if (ok)
      emit timeTyped(it->row(), it->column() == kColStart, t);
    else
      emit timeRejected(it->text());
  });
  connect(this, &QTableWidget::currentCellChanged, this, [this](int row, int, int prev, int) {
    if (!m_filling && row != prev) emit sectionChosen(row);
  });
}

void CalibrationSectionTable::showContent(const Content& c) {
  m_filling = true;
  const QSignalBlocker block(this);
  for (int row = 0; row < 9; ++row) {
    const auto i = static_cast<std::size_t>(row);
    auto set = [&](int col, const QString& text, bool editable = false) {
      auto* it = item(row, col);
      if (!it) {
        it = new QTableWidgetItem;
        setItem(row, col, it);
      }
      it->setText(text);
      it->setFlags(editable ? (Qt::ItemIsSelectable | Qt::ItemIsEnabled | Qt::ItemIsEditable)
                            : (Qt::ItemIsSelectable | Qt::ItemIsEnabled));
      it->setBackground(QBrush());
      it->setForeground(QBrush());
      it->setToolTip({});
      if (col >= kColStart && col <= kColLength)
        it->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
      return it;
    };
    auto* name = set(kColLabel, QString::fromUtf8(cal::kFerrarisLabels[i].data()));
    QFont bold = name->font();
    bold.setBold(true);
    name->setFont(bold);
    name->setForeground(sectionColour(i).darker(130));
    set(kColWhat, QString::fromUtf8(kSectionText[i]));
    const std::optional<cal::SampleRange> r =
        c.sections ? c.sections->ranges[i] : std::optional<cal::SampleRange>{};
    if (r && c.samples && c.times) {
      const auto [t0, t1] = c.times(row);
      set(kColStart, fixedText(t0, 3), true);
      set(kColEnd, fixedText(t1, 3), true);
      set(kColLength, fixedText(t1 - t0, 2));
    } else {
      set(kColStart, QStringLiteral("—"), true);
      set(kColEnd, QStringLiteral("—"), true);
      set(kColLength, QString());
    }
    QString status;
    if (!r) {
      status = tr("missing");
    } else if (c.samples && (r->end > *c.samples || r->size() == 0)) {
      status = tr("out of range");
    } else {
      status = c.accepted[i] ? tr("✓ reviewed") : tr("to review");
    }
    auto* st = set(kColStatus, status);
    if (!r)
      st->setForeground(gradeStyle(Grade::Fail).fg);
    else if (c.accepted[i])
      st->setForeground(gradeStyle(Grade::Pass).fg);

    auto* q = set(kColQuality, QString());
    if (!c.result || !c.grades) continue;
    const SectionQualityCell quality = sectionQualityCell(*c.result, *c.grades, i);
    const GradeStyle gs = gradeStyle(quality.grade);
    q->setText(quality.text);
    q->setBackground(gs.bg);
    q->setForeground(gs.fg);
    q->setToolTip(quality.toolTip);
    st->setBackground(gs.bg);
  }
  if (m_selected >= 0) selectRow(m_selected);
  m_filling = false;
}

void CalibrationSectionTable::showTimes(int index, double t0_s, double t1_s) {
  const QSignalBlocker block(this);
  if (auto* it = item(index, kColStart)) it->setText(fixedText(t0_s, 3));
  if (auto* it = item(index, kColEnd)) it->setText(fixedText(t1_s, 3));
  if (auto* it = item(index, kColLength)) it->setText(fixedText(t1_s - t0_s, 2));
}

void CalibrationSectionTable::selectSection(int index) {
  m_selected = index;
  m_filling = true;
  if (index >= 0)
    selectRow(index);
  else
    clearSelection();
  m_filling = false;
}

}  // namespace gimballab::ui
