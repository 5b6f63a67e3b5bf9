#include "ui/calibration_results_view.hpp"

#include <QGuiApplication>
#include <QPalette>
#include <QStringList>
#include <cmath>

#include "ui/calibration_display.hpp"
#include "ui/theme.hpp"

namespace gimballab::ui {

namespace cal = core::calibration;
using cal::Grade;
using cal::gradeValue;

namespace {

QString heading(const QString& text) {
  return QStringLiteral("<h4 style='margin-bottom:2px'>") + text + QStringLiteral("</h4>");
}

/// A table cell in the colours of `g`; `tip` as its title.
QString graded(const QString& text, Grade g, const QString& tip = {}) {
  const GradeStyle s = gradeStyle(g);
  return QStringLiteral(
             "<td align='right' bgcolor='%1' style='color:%2; padding:2px 6px' title='%4'>%3</td>")
      .arg(s.bg.name(), s.fg.name(), text, tip.toHtmlEscaped());
}

/// `html` with its colour names filled in from the theme in force: {muted} for secondary
/// text, {tablebg} for the background of number tables (readable in light and dark).
QString themed(QString html) {
  html.replace(QStringLiteral("{muted}"), Theme::instance()->mutedTextColour().name());
  html.replace(QStringLiteral("{tablebg}"),
               QGuiApplication::palette().color(QPalette::AlternateBase).name());
  return html;
}

/// The header row of a figures table: the first column left, the others right-aligned with
/// the padding of the graded cells below them (so that neighbouring headers do not run together).
QString headerRow(const QStringList& names) {
  QString h = QStringLiteral(
                  "<table cellspacing='1' cellpadding='0'><tr style='color:{muted}'>"
                  "<td style='padding-right:8px'>") +
              names.front() + QStringLiteral("</td>");
  for (qsizetype i = 1; i < names.size(); ++i)
    h += QStringLiteral("<td align='right' style='padding:0px 6px'>") + names[i] +
         QStringLiteral("</td>");
  return h + QStringLiteral("</tr>");
}

QString labelCell(const QString& label) {
  return QStringLiteral("<tr><td style='padding-right:8px'><b>%1</b></td>").arg(label);
}

QString numberCell(const QString& v, const QString& style = {}) {
  return QStringLiteral("<td align='right' style='padding:2px 8px; %1'>%2</td>").arg(style, v);
}

QString vectorTable(const Eigen::Vector3d& v, int decimals) {
  QString h = QStringLiteral(
      "<table cellspacing='0' style='font-family:monospace; background:{tablebg}'><tr>");
  for (int k = 0; k < 3; ++k) h += numberCell(fixedText(v(k), decimals));
  return h + QStringLiteral("</tr></table>");
}

/// A 3 x 3 matrix, the diagonal in bold.
QString matrixTable(const Eigen::Matrix3d& m, int decimals) {
  QString h =
      QStringLiteral("<table cellspacing='0' style='font-family:monospace; background:{tablebg}'>");
  for (int r = 0; r < 3; ++r) {
    h += QStringLiteral("<tr>");
    for (int k = 0; k < 3; ++k)
      h += numberCell(fixedText(m(r, k), decimals),
                      r == k ? QStringLiteral("font-weight:bold") : QString());
    h += QStringLiteral("</tr>");
  }
  return h + QStringLiteral("</table>");
}

QString quantityRow(const QString& name, const QString& unit, const QString& value) {
  return QStringLiteral(
             "<tr><td valign='middle' style='padding-right:8px'><b>%1</b><br/><span "
             "style='color:{muted}'>%2</span></td>"
             "<td>%3</td></tr>")
      .arg(name, unit, value);
}

/// The settings line and the matrices and biases of both sensors.
QString modelHtml(const cal::FerrarisResult& res, const QString& ua, const QString& ug) {
  const auto& c = res.info;
  QString h =
      QStringLiteral("<p style='color:{muted}'>") +
      QObject::tr(
          "%1 · %2 Hz · expected turn %3° · g = %4 m/s² · raw units acc %5, gyr %6 → m/s², °/s")
          .arg(QString::fromStdString(std::string(cal::calTypeName(c.cal_type))))
          .arg(res.rate_hz, 0, 'g', 6)
          .arg(fixedText(res.expected_angle_deg, 0), fixedText(res.gravity_m_s2, 4), ua, ug) +
      QStringLiteral("</p>");
  h += heading(QObject::tr("Accelerometer")) + QStringLiteral(
                                                   "<p style='color:{muted}; margin-top:0'>acc_raw = "
                                                   "K_a R_a acc + b_a</p><table cellspacing='4'>");
  h += quantityRow(QObject::tr("K_a (diag)"), QObject::tr("%1 per m/s²").arg(ua),
                   vectorTable(c.K_a.diagonal(), 4));
  h += quantityRow(QObject::tr("R_a"), QObject::tr("unit rows"), matrixTable(c.R_a, 5));
  h += quantityRow(QObject::tr("b_a"), ua, vectorTable(c.b_a, 3));
  h += QStringLiteral("</table>") + heading(QObject::tr("Gyroscope")) +
       QStringLiteral(
           "<p style='color:{muted}; margin-top:0'>gyr_raw = K_g R_g gyr + K_ga acc + b_g</p><table "
           "cellspacing='4'>");
  h += quantityRow(QObject::tr("K_g (diag)"), QObject::tr("%1 per °/s").arg(ug),
                   vectorTable(c.K_g.diagonal(), 4));
  h += quantityRow(QObject::tr("R_g"), QObject::tr("unit rows"), matrixTable(c.R_g, 5));
  h += quantityRow(QObject::tr("K_ga"), QObject::tr("%1 per m/s²").arg(ug), matrixTable(c.K_ga, 5));
  h += quantityRow(QObject::tr("b_g"), ug, vectorTable(c.b_g, 3));
  return h + QStringLiteral("</table>");
}

QString staticsHtml(const cal::FerrarisResult& res, const cal::GradeLimits& lim,
                    const QString& ug) {
  QString h = heading(QObject::tr("Static positions"));
  h += headerRow({QObject::tr("section"), QObject::tr("|acc| STD"), QObject::tr("gyr STD"),
                  QObject::tr("tilt"), QObject::tr("|acc_cal| − g")});
  for (const auto& s : res.quality.statics) {
    h += labelCell(QString::fromStdString(s.label));
    h += graded(QObject::tr("%1 %").arg(fixedText(s.acc_norm_std_rel * 100.0, 2)),
                gradeValue(s.acc_norm_std_rel, lim.acc_std_rel_warn, lim.acc_std_rel_fail));
    if (s.gyr_std_dps)
      h +=
          graded(QObject::tr("%1 °/s").arg(fixedText(*s.gyr_std_dps, 2)),
                 s.motion ? Grade::Fail
                          : gradeValue(*s.gyr_std_dps, lim.gyr_std_dps_warn, lim.gyr_std_dps_fail));
    else
      h += graded(QObject::tr("%1 %2").arg(fixedText(s.gyr_std, 2), ug),
                  s.motion ? Grade::Fail : Grade::Pass);
    h += graded(QObject::tr("%1°").arg(fixedText(s.position_tilt_deg, 1)),
                gradeValue(s.position_tilt_deg, lim.tilt_deg_warn, lim.tilt_deg_fail));
    h += graded(QObject::tr("%1 m/s²").arg(fixedText(s.acc_cal_error_m_s2, 3)),
                gradeValue(s.acc_cal_error_m_s2, lim.acc_cal_error_warn, lim.acc_cal_error_fail));
    h += QStringLiteral("</tr>");
  }
  return h + QStringLiteral("</table>");
}

QString turnsHtml(const cal::FerrarisResult& res, const cal::GradeLimits& lim, const QString& ug) {
  QString h = heading(QObject::tr("Turns"));
  h += headerRow({QObject::tr("section"), QObject::tr("raw turn"), QObject::tr("axis offset"),
                  QObject::tr("calibrated turn"), QObject::tr("sense")});
  for (const auto& s : res.quality.rotations) {
    h += labelCell(QString::fromStdString(s.label));
    if (s.angle_raw_deg) {
      const double rel = std::abs(*s.angle_raw_deg) / std::abs(res.expected_angle_deg) - 1.0;
      h += graded(QObject::tr("%1°").arg(fixedText(*s.angle_raw_deg, 1)),
                  gradeValue(rel, lim.angle_rel_warn, lim.angle_rel_fail));
    } else {
      h += graded(QObject::tr("%1 %2·s").arg(fixedText(s.integral_raw.norm(), 0), ug), Grade::Pass,
                  QObject::tr("raw gyro unit has no known scale: the angle is not checked"));
    }
    h += graded(QObject::tr("%1°").arg(fixedText(s.axis_offset_deg, 2)),
                gradeValue(s.axis_offset_deg, lim.axis_offset_deg_warn, lim.axis_offset_deg_fail));
    h += graded(QObject::tr("%1°").arg(fixedText(s.angle_cal_deg, 1)), Grade::Pass);
    h += graded(s.sense_matches ? QObject::tr("as expected") : QObject::tr("reversed"),
                s.sense_matches ? Grade::Pass : Grade::Fail);
    h += QStringLiteral("</tr>");
  }
  return h + QStringLiteral("</table>");
}

QString nonOrthogonalityHtml(const cal::FerrarisResult& res, const cal::GradeLimits& lim) {
  QString h = heading(QObject::tr("Non-orthogonality (90° − angle between columns)"));
  h += headerRow({QString(), QStringLiteral("x–y"), QStringLiteral("x–z"), QStringLiteral("y–z")});
  for (const auto& [name, a] :
       {std::pair{QStringLiteral("R_a"), res.quality.R_a_non_orthogonality_deg},
        std::pair{QStringLiteral("R_g"), res.quality.R_g_non_orthogonality_deg}}) {
    h += labelCell(name);
    for (double v : {a.xy, a.xz, a.yz})
      h += graded(QObject::tr("%1°").arg(fixedText(v, 3)),
                  gradeValue(v, lim.non_orth_deg_warn, lim.non_orth_deg_fail));
    h += QStringLiteral("</tr>");
  }
  return h + QStringLiteral("</table>");
}

/// The figures that are not a pass, then the limits they were graded against.
QString checksHtml(const cal::GradedItem& overall, const cal::GradeLimits& lim) {
  QString h = heading(QObject::tr("Checks"));
  if (overall.reasons.empty()) {
    h += QStringLiteral("<p style='color:%1'>").arg(gradeStyle(Grade::Pass).fg.name()) +
         QObject::tr("✓ nothing to report") + QStringLiteral("</p>");
  } else {
    h += QStringLiteral("<ul style='margin-left:-20px'>");
    for (const auto& w : overall.reasons)
      h += QStringLiteral("<li>%1</li>").arg(QString::fromStdString(w).toHtmlEscaped());
    h += QStringLiteral("</ul>");
  }
  const auto n = [](double v) { return QString::number(v, 'g', 6); };
  const QString limits =
      QObject::tr(
          "Limits: pass ≤ warn limit < warn ≤ fail limit < fail. |acc| STD %1 / %2 % of g, gyr STD "
          "%3 / %4 °/s, "
          "tilt %5 / %6°, |acc_cal| − g %7 / %8 m/s², turn %9 / %10 % off, axis %11 / %12°, "
          "non-orthogonality %13 / %14°.")
          .arg(n(100.0 * lim.acc_std_rel_warn), n(100.0 * lim.acc_std_rel_fail),
               n(lim.gyr_std_dps_warn), n(lim.gyr_std_dps_fail), n(lim.tilt_deg_warn),
               n(lim.tilt_deg_fail), n(lim.acc_cal_error_warn), n(lim.acc_cal_error_fail),
               n(100.0 * lim.angle_rel_warn))
          .arg(n(100.0 * lim.angle_rel_fail), n(lim.axis_offset_deg_warn),
               n(lim.axis_offset_deg_fail), n(lim.non_orth_deg_warn), n(lim.non_orth_deg_fail));
  return h + QStringLiteral("<p style='color:{muted}'>") + limits.toHtmlEscaped() +
         QStringLiteral("</p>");
}

}  // namespace

CalibrationResultsView::CalibrationResultsView(QWidget* parent) : QTextBrowser(parent) {
  setOpenLinks(false);
}

void CalibrationResultsView::showResult(const cal::FerrarisResult& r,
                                        const cal::CalibrationGrades& grades,
                                        const cal::GradeLimits& limits) {
  const QString ua = unitText(r.info.from_acc_unit.value_or("?")).toHtmlEscaped();
  const QString ug = unitText(r.info.from_gyr_unit.value_or("?")).toHtmlEscaped();
  setHtml(themed(modelHtml(r, ua, ug) + staticsHtml(r, limits, ug) + turnsHtml(r, limits, ug) +
          nonOrthogonalityHtml(r, limits) + checksHtml(grades.overall, limits)));
}

void CalibrationResultsView::showHint(const QString& html) {
  setHtml(themed(QStringLiteral("<p style='color:{muted}'>") + html + QStringLiteral("</p>")));
}

QString calibrationVerdictHtml(const cal::GradedItem& overall) {
  const GradeStyle gs = gradeStyle(overall.grade);
  const int points = static_cast<int>(overall.reasons.size());
  return QObject::tr("<span style='font-size:13pt'><b>%1 %2</b></span> &nbsp; %3")
      .arg(QString::fromUtf8(gs.symbol), gradeLabel(overall.grade).toUpper(),
           overall.grade == Grade::Pass
               ? QObject::tr("every figure is within its limits")
               : QObject::tr("%n point(s) to look at, listed under Checks", "", points));
}

SectionQualityCell sectionQualityCell(const cal::FerrarisResult& r,
                                      const cal::CalibrationGrades& grades, std::size_t index) {
  SectionQualityCell cell;
  const std::string gu = r.info.from_gyr_unit.value_or("?");
  cal::GradedItem g;
  QString text;
  if (index < cal::kStaticSections) {
    if (index >= r.quality.statics.size() || index >= grades.statics.size()) return cell;
    const auto& s = r.quality.statics[index];
    g = grades.statics[index];
    text = QObject::tr("|a| σ %1 %  ·  gyr σ %2  ·  tilt %3°  ·  |a_cal|−g %4 m/s²")
               .arg(fixedText(s.acc_norm_std_rel * 100.0, 2))
               .arg(s.gyr_std_dps ? QObject::tr("%1 °/s").arg(fixedText(*s.gyr_std_dps, 2))
                                  : QObject::tr("%1 %2").arg(fixedText(s.gyr_std, 2), unitText(gu)))
               .arg(fixedText(s.position_tilt_deg, 1))
               .arg(fixedText(s.acc_cal_error_m_s2, 3));
  } else {
    const std::size_t k = index - cal::kStaticSections;
    if (k >= r.quality.rotations.size() || k >= grades.rotations.size()) return cell;
    const auto& s = r.quality.rotations[k];
    g = grades.rotations[k];
    if (!s.sense_matches) text = QObject::tr("turned the other way  ·  ");
    text += QObject::tr("axis %1° off  ·  ").arg(fixedText(s.axis_offset_deg, 2));
    text += s.angle_raw_deg
                ? QObject::tr("turned %1°").arg(fixedText(*s.angle_raw_deg, 1))
                : QObject::tr("∫ %1 %2·s").arg(fixedText(s.integral_raw.norm(), 0), unitText(gu));
  }
  const GradeStyle gs = gradeStyle(g.grade);
  cell.grade = g.grade;
  cell.text =
      QStringLiteral("%1 %2  ·  %3").arg(QString::fromUtf8(gs.symbol), gradeLabel(g.grade), text);
  QStringList why;
  for (const auto& w : g.reasons) why << QString::fromStdString(w);
  cell.toolTip =
      why.isEmpty() ? QObject::tr("All figures within limits") : why.join(QLatin1Char('\n'));
  return cell;
}

}  // namespace gimballab::ui
